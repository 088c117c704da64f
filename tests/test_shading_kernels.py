"""The row kernels against the scalar path, for every model x D x G x F x normalisation;
the scalar path, the rows and the term buffers against the published Cook-Torrance
formulas; reciprocity of the physical BRDF; the renderer uses the kernel its frame names."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from shadelab.shading.material import Material
from shadelab.shading import shader_for
from shadelab.shading.models import KERNEL_KEYS, kernel_key, pack_params, shade, specular_factor
from shadelab.shading.term_kernel import TERM_ROWS

from brdf_reference import cook_torrance_reference


def material_of(key, roughness=0.3, f0=0.5, shininess=10.0):
    parts = key.split("/")
    m = dict(model=parts[0], ambient=(0.1, 0.2, 0.3), diffuse=(0.5, 0.4, 0.3), specular=(0.9, 0.8, 0.7),
             shininess=shininess, roughness=roughness, f0=f0, distribution="beckmann", geometry="v_cavity",
             fresnel="schlick", normalization="text")
    if len(parts) > 1:
        m.update(distribution=parts[1], geometry=parts[2], fresnel=parts[3], normalization=parts[4])
    return Material.of(m)


LIGHT = dict(position=(0.0, 3.0, 4.0), ambient=(0.2, 0.2, 0.2), diffuse=(1.0, 0.9, 0.8), specular=(1.0, 1.0, 1.0))


def unit(v):
    return v / np.linalg.norm(v, axis=0, keepdims=True)


def samples(rng, light, eye, count=96):
    """(n, p) (3, count): random unit normals and points, a third of them grazing: the normal
    turned to within 1e-2 .. 1e-6 rad of perpendicular to l or v."""
    p = rng.uniform(-1, 1, (3, count))
    n = unit(rng.normal(size=(3, count)))
    for i in range(count // 3):
        towards = unit(np.asarray(light if i % 2 else eye, float)[:, None] - p[:, i:i + 1])[:, 0]
        side = np.cross(towards, rng.normal(size=3))
        side /= np.linalg.norm(side)
        eps = 10.0 ** rng.uniform(-6, -2)
        n[:, i] = unit((side + eps * towards)[:, None])[:, 0]
    return n, p


@pytest.mark.parametrize("key", KERNEL_KEYS)
@settings(max_examples=8)
@given(st.floats(0.01, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 500.0), st.booleans(), st.integers(0, 2 ** 31))
def test_row_kernel_equals_the_scalar_path(key, roughness, f0, shininess, ortho, seed):
    rng = np.random.default_rng(seed)
    light = dict(LIGHT, position=tuple(rng.uniform(-5, 5, 3)))
    eye = tuple(rng.uniform(-5, 5, 3))
    view_dir = tuple(unit(rng.normal(size=(3, 1)))[:, 0]) if ortho else None
    mat = material_of(key, roughness, f0, shininess)
    shader = shader_for(mat, light, eye, view_dir)
    assert shader.key == key == kernel_key(mat)
    n, p = samples(rng, light["position"], eye)
    out = shader.lit_points(n.T, p.T)
    expected = np.array([shade(shader.params, *n[:, i], *p[:, i]) for i in range(n.shape[1])]).T
    # The row loop runs with fast-math (contractions, reassociation): equal to rounding,
    # amplified at most by the text formula's 1 / ((n.v)(n.l)) at grazing angles.
    assert np.allclose(out, expected, rtol=1e-6, atol=1e-9)
    assert np.isfinite(out).all()


COOK_TORRANCE_KEYS = tuple(k for k in KERNEL_KEYS if k.startswith("cook_torrance/"))
# Term kernels that between them hold every D x normalisation, every G x D, every F and
# both S (each key's term kernel is a compile of its own: a few seconds).
TERM_KEYS = ("cook_torrance/beckmann/v_cavity/schlick/text", "cook_torrance/beckmann/smith/schlick_vh/physical",
             "cook_torrance/ggx/smith/simple/text", "cook_torrance/ggx/v_cavity/schlick/physical")
_ANGLE = st.floats(0.0, math.pi)
_TURN = st.floats(0.0, 2 * math.pi)


def _polar(theta, phi):
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])


@pytest.mark.parametrize("key", COOK_TORRANCE_KEYS)
@settings(max_examples=12)
@given(st.floats(0.01, 1.0), st.floats(0.0, 1.0), st.lists(st.tuples(_ANGLE, _TURN, _ANGLE, _TURN), min_size=1,
                                                            max_size=12))
def test_scalar_path_rows_and_term_buffers_are_the_published_formulas(key, roughness, f0, directions):
    """At random l and v about n = +z (below the horizon too): the scalar path's S, the row
    kernel's colour (ka = kd = 0, ks Is = 1: the colour is S) and, for TERM_KEYS, the term
    kernel's D, F, G and S equal an independent implementation of the published formulas
    (tests/brdf_reference.py), for every D, G, F and normalisation. The three share one
    composition of terms.py's functions (shading/models.py); a slip in it, in a term or
    in the scalar path's choice of terms fails here."""
    parts = key.split("/")
    mat = Material.of(dict(model="cook_torrance", distribution=parts[1], geometry=parts[2], fresnel=parts[3],
                           normalization=parts[4], ambient=(0.0,) * 3, diffuse=(0.0,) * 3, specular=(1.0,) * 3,
                           roughness=roughness, f0=f0))
    n = np.array([0.0, 0.0, 1.0])
    zero = np.zeros((1, 3))
    rows = [TERM_ROWS[name][0] for name in ("D", "F", "G", "S")]
    for theta_l, phi_l, theta_v, phi_v in directions:
        l, v = _polar(theta_l, phi_l), _polar(theta_v, phi_v)
        if 0.0 < np.linalg.norm(l + v) < 1e-6:
            continue  # l nearly -v: h = normalize(l + v) is lost to rounding (l = -v exactly is kept)
        d, f, g, s = cook_torrance_reference(mat, l, v)
        # The light and the eye along l and v from the point: the kernels' own l and v.
        shader = shader_for(mat, dict(LIGHT, specular=(1.0,) * 3, position=tuple(4.0 * l)), tuple(4.0 * v))
        assert shader.key == key
        close = dict(rel=1e-9, abs=1e-20)  # abs: D below 1e-30 is taken as 0 (terms.py)
        assert specular_factor(shader.params, *n, *l, *v) == pytest.approx(s, **close)
        assert shader.lit_points(n[None, :], zero)[:, 0] == pytest.approx([s] * 3, **close)
        if key in TERM_KEYS:
            terms = shader.term_points(n[None, :], zero)[rows, 0]
            assert terms == pytest.approx([d, f, g, s], **close)


def _random_unit(draw):
    v = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
    return v / np.linalg.norm(v) if np.linalg.norm(v) > 1e-3 else np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("dist", ["beckmann", "ggx"])
@pytest.mark.parametrize("geom", ["v_cavity", "smith"])
@given(st.data(), st.floats(0.05, 1.0))
def test_physical_brdf_is_reciprocal(dist, geom, data, roughness):
    """f_r(l, v) = f_r(v, l) (Helmholtz): with S = pi f_r (n.l), S(l, v) / (n.l) is
    symmetric. Fresnel on v.h (schlick_vh) is the symmetric choice."""
    n = np.array([0.0, 0.0, 1.0])
    l, v = _random_unit(data.draw), _random_unit(data.draw)
    if n @ l < 0.05 or n @ v < 0.05:
        return
    key = f"cook_torrance/{dist}/{geom}/schlick_vh/physical"
    params = pack_params(material_of(key, roughness), LIGHT, (0.0, 0.0, 5.0))
    forward = specular_factor(params, *n, *l, *v) / (n @ l)
    backward = specular_factor(params, *n, *v, *l) / (n @ v)
    assert forward == pytest.approx(backward, rel=1e-9, abs=1e-12)
    # Not vacuous: the swap changes n.l and n.v, so an unbalanced S would show.
    if forward > 1e-6:
        assert specular_factor(params, *n, *l, *v) != pytest.approx(specular_factor(params, *n, *v, *l), rel=1e-3) \
            or abs(n @ l - n @ v) < 1e-3


@pytest.mark.parametrize("key", ["phong", "cook_torrance/ggx/smith/simple/physical"])
def test_the_renderer_runs_the_kernel_its_frame_names(key, monkeypatch):
    """The frame's shader carries the key of its material; the per-pixel pass was given
    the entry point of exactly that key's row kernel; its pixels are the scalar path's colours."""
    from shadelab import Renderer, Scene
    from shadelab.pipeline import draw
    from shadelab.pipeline.setup import ORIG
    from shadelab.pipeline.shade_pass import original_barycentrics, shade_per_pixel
    from shadelab.shading.entry_points import lit_entry

    parts = key.split("/")
    changes = {"material.model": parts[0], "render.width": 64, "render.height": 48}
    if len(parts) > 1:
        changes.update({"material.distribution": parts[1], "material.geometry": parts[2],
                        "material.fresnel": parts[3], "material.normalization": parts[4]})
    passed = []

    def spy(*args):
        passed.append(args[3])
        return shade_per_pixel(*args)

    monkeypatch.setattr(draw, "shade_per_pixel", spy)
    r = Renderer()
    image = r.render(Scene.default().updated(changes))
    assert r.frame.shader.key == key
    assert passed == [lit_entry(key)]
    assert lit_entry("cook_torrance/beckmann/v_cavity/schlick/text") != passed[0]  # the default's is another
    # Pixels against the scalar path at the interpolated normal and point.
    fb, drawn, mesh = r.framebuffer, r.drawn, r.mesh
    ys, xs = np.nonzero(fb.vis_tri >= 0)
    for y, x in list(zip(ys, xs))[::37]:
        t = int(fb.vis_tri[y, x])
        orig = int(drawn.setup.tri_i[t, ORIG])
        q = np.asarray(original_barycentrics(drawn.setup, t, x, y))
        idx = mesh.triangles[orig]
        nrm = q @ drawn.n_world[idx]
        rgb = np.clip(shade(r.frame.shader.params, *(nrm / np.linalg.norm(nrm)), *(q @ drawn.p_world[idx])), 0, 1)
        assert np.abs(np.floor(rgb * 255 + 0.5) - image[y, x]).max() <= 1


@pytest.mark.parametrize("key", ["blinn_phong", "cook_torrance/ggx/smith/simple/physical"])
def test_an_entry_point_is_its_twin_called_directly(key):
    """shading/entry_points: the passes call the float32 row and term kernels through
    their addresses; the entry point must be the twin itself, on rows wider than count
    (the passes' scratch rows), writing only the first count columns."""
    from numba import njit

    from shadelab.shading.models import shade_samples
    from shadelab.shading.entry_points import call_rows, lit_entry, terms_entry
    from shadelab.jit.twins import single
    from shadelab.shading.term_kernel import N_TERM_ROWS, shade_terms

    @njit
    def through(entry, params, count, n, p, out):
        call_rows(entry, params, count, n, p, out)

    rng = np.random.default_rng(7)
    width, count = 37, 29
    n = rng.normal(size=(3, width))
    n = (n / np.linalg.norm(n, axis=0)).astype(np.float32)
    p = rng.uniform(-1, 1, size=(3, width)).astype(np.float32)
    params = pack_params(material_of(key), LIGHT, (0.0, 0.0, 5.0)).astype(np.float32)
    for entry, twin, rows in ((lit_entry(key), single(shade_samples), 3),
                              (terms_entry(key), single(shade_terms), N_TERM_ROWS)):
        direct, via = np.full((rows, width), -7.0, np.float32), np.full((rows, width), -7.0, np.float32)
        twin(key, params, count, n, p, direct)
        through(entry, params, count, n, p, via)
        assert np.array_equal(via, direct, equal_nan=True)
        assert (via[:, count:] == -7.0).all() and not (via[:, :count] == -7.0).all()


def test_an_entry_point_is_made_only_for_a_kernel_key():
    from shadelab.shading.entry_points import lit_entry, terms_entry

    for entry in (lit_entry, terms_entry):
        with pytest.raises(ValueError, match="KERNEL_KEYS"):
            entry("phong'); import os; ('")
