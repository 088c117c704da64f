"""The same frame through OpenGL 4.5 on Mesa's llvmpipe (moderngl, standalone EGL context):
the strongest CPU rasterizer there is, as a yardstick for speed and a second opinion on the
image. A test oracle (tests/test_llvmpipe_agreement.py) and the benchmark's yardstick
(benchmarks/bench_llvmpipe.py); shadelab itself never imports this.

It draws exactly the triangles shadelab draws, with the matrices of shadelab's Frame, and
lights them per pixel with the same formulas (a GLSL port of shading/models.py); on a
mesh's normal field (the torus hull's tube, geometry/normal_field.py) per pixel with the
field's normal at the fragment's model point, as shadelab's gather evaluates it."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

__all__ = ["GLReference", "from_record", "as_drawn", "MISTAKE_FLAGS", "srgb_encode", "face_attributes"]

# The lighting, shared by the vertex shader (Gouraud and flat: lit at the vertices or the
# polygon's centroid) and the fragment shader (per pixel). ``flags`` injects the known
# mistakes of the grader's library (shadelab grade), each written here in GLSL on its own:
# MISTAKE_FLAGS names the bits.
_LIGHTING = """
const float PI = 3.14159265358979;
const float M_MIN = 1e-3;
const float S_MAX = 1e30;
uniform vec3 eye, view_dir, light_pos, Ia, Id, Is, ka, kd, ks;
uniform float shininess, blinn_shininess, roughness, f0;
uniform int model, dist, geom, fres, norm_mode, ortho, tonemap, flags;
uniform float exposure_gain;

float d_term(float c, float m) {
    if (c <= 0.0) return 0.0;
    float m2 = max(m, M_MIN) * max(m, M_MIN);
    float c2 = c * c;
    float pi = (flags & 16) != 0 ? 1.0 : PI;  // D without its 1/pi
    if (dist == 1) { float t = (m2 - 1.0) * c2 + 1.0; return m2 / (pi * t * t); }
    float k = norm_mode == 1 ? pi : 4.0;
    return exp((c2 - 1.0) / (m2 * c2)) / (k * m2 * c2 * c2);
}
float g1(float x, float m) {
    if (x <= 0.0) return 0.0;
    float mm = max(m, M_MIN);
    if (dist == 1) return 2.0 * x / (x + sqrt(mm * mm + (1.0 - mm * mm) * x * x));
    float s = sqrt(max(0.0, 1.0 - x * x));
    if (x >= 1.6 * mm * s) return 1.0;
    float a = x / (mm * s);
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
}
float spec(vec3 n, vec3 l, vec3 v) {
    float nl = dot(n, l);
    if (model == 0) return 0.0;
    if (model == 1) {  // 64: reflect(l, n) = l - 2 (n.l) n, the reflection reversed
        vec3 r = (flags & 64) != 0 ? l - 2.0 * nl * n : 2.0 * nl * n - l;
        return pow(max(0.0, dot(r, v)), shininess);
    }
    vec3 hs = l + v;
    vec3 h = dot(hs, hs) < 1e-30 ? n : normalize(hs);
    float nh = dot(n, h);
    if (model == 2) return pow(max(0.0, (flags & 1) != 0 ? dot(n, hs) : nh), blinn_shininess);  // H unnormalised
    float nv = dot(n, v);
    if (nv <= 0.0) return 0.0;
    float vh = max(0.0, dot(v, h));
    float d = d_term(nh, roughness);
    float g = geom == 1 ? g1(nl, roughness) * g1(nv, roughness)
                        : (vh <= 1e-12 ? 1.0 : min(1.0, min(2.0 * nh * nv / vh, 2.0 * nh * nl / vh)));
    float f;
    if (fres == 0) f = f0 + (1.0 - f0) * pow(1.0 - clamp(nv, 0.0, 1.0), 5.0);
    else if (fres == 1) f = f0 + (1.0 - f0) * pow(1.0 - clamp(vh, 0.0, 1.0), 5.0);
    else f = 1.0 / (1.0 + max(nv, 0.0));
    float s = norm_mode == 1 ? PI * f * g * d / (4.0 * nv) : f * g * d / (nv * nl);
    return min(s, S_MAX);
}
vec3 tone_map(vec3 x) {  // pipeline/tonemap.py: clamp, Reinhard 2002, Narkowicz's ACES fit
    x = max(x * exposure_gain, 0.0);
    if (tonemap == 1) return x / (1.0 + x);
    if (tonemap == 2) return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
    return min(x, 1.0);
}
vec3 lit(vec3 n_in, vec3 p) {  // tone-mapped colour at world point p with (any length) normal n_in
    vec3 n = normalize(n_in);
    if ((flags & 32) != 0) n = -n;  // normals flipped
    vec3 l = normalize(light_pos - p);
    if ((flags & 8) != 0) l = -l;  // the light vector reversed
    vec3 v = ortho == 1 ? view_dir : normalize(eye - p);  // orthographic: V is constant
    float nl = dot(n, l);
    float s = (nl > 0.0 || (flags & 4) != 0) ? spec(n, l, v) : 0.0;  // 4: the specular's guard missing
    float diffuse = (flags & 2) != 0 ? nl : max(0.0, nl);  // 2: max(0, n.l) missing
    return tone_map(ka * Ia + kd * Id * diffuse + ks * Is * s);
}
"""

_VERTEX = """
#version 330
uniform mat4 world_from_model;
uniform mat4 clip_from_world;
uniform mat3 normal_from_model;
uniform int lighting;  // 0 per pixel, 1 Gouraud (at the vertices), 2 flat (at the polygon's centroid)
in vec3 in_position;
in vec3 in_normal;
in vec3 in_face_normal;
in vec3 in_face_centroid;
in float in_tube;  // 1 on the normal field's triangles
out vec3 p_world;
out vec3 n_world;
out vec3 v_colour;
out vec3 p_model;
flat out float v_tube;
""" + _LIGHTING + """
void main() {
    vec4 p = world_from_model * vec4(in_position, 1.0);
    p_world = p.xyz;
    n_world = normal_from_model * in_normal;
    p_model = in_position;
    v_tube = in_tube;
    v_colour = vec3(0.0);
    if (lighting == 1) v_colour = lit(n_world, p_world);
    if (lighting == 2) v_colour = lit(normal_from_model * in_face_normal,
                                      (world_from_model * vec4(in_face_centroid, 1.0)).xyz);
    gl_Position = clip_from_world * p;
}
"""

_FRAGMENT = """
#version 330
uniform int lighting;
uniform int srgb_count;  // sRGB encodings of the body's colour: 0, 1, or 2 (the mistake)
uniform mat3 normal_from_model;
uniform vec3 field_centre, field_axis;  // the torus tube's normal field, model space
uniform float field_radius;
in vec3 p_world;
in vec3 n_world;
in vec3 v_colour;
in vec3 p_model;
flat in float v_tube;
out vec4 colour;
""" + _LIGHTING + """
vec3 srgb(vec3 x) {
    x = clamp(x, 0.0, 1.0);
    return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), x));
}
vec3 tube_normal(vec3 p) {  // geometry/normal_field.py: g - R q / |q|
    vec3 g = p - field_centre;
    vec3 q = g - dot(g, field_axis) * field_axis;
    return g - field_radius * normalize(q);
}
void main() {
    vec3 n = v_tube > 0.5 ? normal_from_model * tube_normal(p_model) : n_world;
    vec3 c = lighting == 0 ? lit(n, p_world) : v_colour;
    for (int i = 0; i < srgb_count; ++i) c = srgb(c);
    colour = vec4(c, 1.0);
}
"""

# The mistakes the shaders can inject (``set_frame(..., flags=...)``): their bits.
MISTAKE_FLAGS = {"h_not_normalised": 1, "n_dot_l_unclamped": 2, "specular_unclamped": 4, "light_reversed": 8,
                 "ct_without_pi": 16, "normals_flipped": 32, "reflection_reversed": 64}


def srgb_encode(x):
    """IEC 61966-2-1, numpy (the background's encoding, for clearing)."""
    x = np.clip(np.asarray(x, float), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


_CODES = {"model": ("lambert", "phong", "blinn_phong", "cook_torrance"), "dist": ("beckmann", "ggx"),
          "geom": ("v_cavity", "smith"), "fres": ("schlick", "schlick_vh", "simple"),
          "norm_mode": ("text", "physical")}
_MATERIAL_KEY = {"model": "model", "dist": "distribution", "geom": "geometry", "fres": "fresnel",
                 "norm_mode": "normalization"}


class GLReference:
    """An llvmpipe context with one framebuffer; ``render(frame, mesh, background)`` -> (h, w, 3) uint8."""

    def __init__(self):
        import moderngl

        self.ctx = moderngl.create_standalone_context(backend="egl")
        self.renderer_name = self.ctx.info["GL_RENDERER"]
        self.program = self.ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
        self._mesh = None
        self._vao = None
        self._fbo = None
        self._size = None

    def _bind_mesh(self, mesh):
        """One vertex per triangle corner: position, normal, and its polygon's normal and
        centroid (model space; the flat lighting's), from face_attributes."""
        if self._mesh is mesh:
            return
        tri = np.asarray(mesh.triangles, np.int64)
        face_n, face_c = face_attributes(mesh)
        corners = tri.ravel()
        per_triangle = np.repeat(np.arange(len(tri)), 3)
        field = getattr(mesh, "normal_field", None)
        tube = np.zeros(len(tri)) if field is None else np.asarray(field.triangles, float)
        vertices = np.hstack([np.asarray(mesh.positions, float)[corners], np.asarray(mesh.normals, float)[corners],
                              face_n[per_triangle], face_c[per_triangle], tube[per_triangle, None]]).astype("f4")
        vbo = self.ctx.buffer(vertices.tobytes())
        self._vao = self.ctx.vertex_array(self.program, [(vbo, "3f 3f 3f 3f 1f", "in_position", "in_normal",
                                                          "in_face_normal", "in_face_centroid", "in_tube")])
        self._mesh = mesh

    def _bind_size(self, width, height):
        if self._size == (width, height):
            return
        colour = self.ctx.renderbuffer((width, height), components=4)
        depth = self.ctx.depth_renderbuffer((width, height))
        self._fbo = self.ctx.framebuffer(color_attachments=[colour], depth_attachment=depth)
        self._size = (width, height)

    def set_frame(self, frame, mesh=None, cull: bool | None = None, tonemap: str | None = None,
                  exposure: float | None = None, flags: int = 0, lighting: str = "phong", srgb_count: int = 0,
                  front_face: str = "ccw"):
        """Upload the mesh (once) and every uniform of ``frame``: a shadelab Frame (its mesh
        with the normals it interpolates, its culling and tone map), or a frame built from a
        record (from_record) with its mesh and tone given; explicit arguments win."""
        import moderngl

        settings = getattr(frame, "settings", None)
        if mesh is None:  # one drawn mesh per (mesh, normals): uploaded once, not every frame
            key = (id(frame.mesh.mesh), id(frame.vertex_normals), id(frame.normal_field))
            if getattr(self, "_drawn_key", None) != key:
                self._drawn_key, self._drawn = key, as_drawn(frame.mesh.mesh, frame.vertex_normals,
                                                             frame.normal_field)
            mesh = self._drawn
        cull = cull if cull is not None else (settings.cull if settings else True)
        tonemap = tonemap or (settings.tonemap if settings else "clamp")
        exposure = exposure if exposure is not None else (settings.exposure if settings else 0.0)
        self._bind_mesh(mesh)
        self._bind_size(frame.width, frame.height)
        p = self.program
        p["world_from_model"].write(frame.world_from_model.T.astype("f4").tobytes())
        p["clip_from_world"].write(frame.clip_from_world.T.astype("f4").tobytes())
        linear = frame.world_from_model[:3, :3]
        p["normal_from_model"].write((linear / np.cbrt(np.linalg.det(linear))).T.astype("f4").tobytes())
        self._set_field(mesh)
        p["eye"].value = tuple(frame.camera.eye_world)
        ortho = frame.camera.projection == "orthographic"
        p["ortho"].value = int(ortho)
        # The direction towards the viewer: view space's +z axis, in world coordinates.
        toward = frame.view_from_world[2, :3]
        p["view_dir"].value = tuple(toward / np.linalg.norm(toward))
        light, mat = frame.light, frame.material
        p["light_pos"].value = tuple(_light(light, "position"))
        for name, value in (("Ia", _light(light, "ambient")), ("Id", _light(light, "diffuse")),
                            ("Is", _light(light, "specular")),
                            ("ka", _light(mat, "ambient")), ("kd", _light(mat, "diffuse")),
                            ("ks", _light(mat, "specular"))):
            p[name].value = tuple(value)
        for name in ("shininess", "blinn_shininess", "roughness", "f0"):
            p[name].value = float(_light(mat, name))
        p["tonemap"].value = ("clamp", "reinhard", "aces").index(tonemap)
        p["exposure_gain"].value = 2.0 ** exposure
        p["flags"].value = int(flags)
        p["lighting"].value = ("phong", "gouraud", "flat").index(lighting)
        p["srgb_count"].value = int(srgb_count)
        self.ctx.front_face = front_face
        for uniform, choices in _CODES.items():
            p[uniform].value = choices.index(_light(mat, _MATERIAL_KEY[uniform]))
        self.ctx.enable(moderngl.DEPTH_TEST)
        if cull:
            self.ctx.enable(moderngl.CULL_FACE)
        else:
            self.ctx.disable(moderngl.CULL_FACE)

    def _set_field(self, mesh):
        """The uniforms of ``mesh``'s normal field (the torus tube's; unused without one)."""
        field, p = getattr(mesh, "normal_field", None), self.program
        p["field_centre"].value = tuple(field.centre) if field is not None else (0.0, 0.0, 0.0)
        p["field_axis"].value = tuple(field.axis) if field is not None else (0.0, 0.0, 1.0)
        p["field_radius"].value = float(field.major_radius) if field is not None else 0.0

    def draw(self, background) -> np.ndarray:
        """Draw and read back: the timed part."""
        self._fbo.use()
        self._fbo.clear(*background, 1.0, depth=1.0)
        self._vao.render(moderngl_triangles())
        w, h = self._size
        data = self._fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]  # GL rows start at the bottom


def moderngl_triangles():
    import moderngl

    return moderngl.TRIANGLES


def face_attributes(mesh):
    """(T, 3) per triangle its polygon's unit normal (Newell's method over the polygon's
    vertices) and centroid (the mean of its vertices), model space: what flat shading
    lights. A mesh without polygons (``polygons`` and ``triangle_polygon``) uses each
    triangle as its own polygon."""
    positions = np.asarray(mesh.positions, float)
    tri = np.asarray(mesh.triangles, np.int64)
    polygons = getattr(mesh, "polygons", None)
    owner = getattr(mesh, "triangle_polygon", None)
    if polygons is None or owner is None:
        polygons, owner = [list(t) for t in tri], np.arange(len(tri))
    normals, centroids = [], []
    for poly in polygons:
        p = positions[np.asarray(poly, np.int64)]
        q = np.roll(p, -1, axis=0)
        n = np.array([((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])).sum(), ((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])).sum(),
                      ((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])).sum()])
        normals.append(n / np.linalg.norm(n))
        centroids.append(p.mean(axis=0))
    owner = np.asarray(owner, np.int64)
    return np.asarray(normals)[owner], np.asarray(centroids)[owner]


def _light(light, name):
    """A field of the Frame's Light or Material, or of a record's light or material table."""
    return light[name] if isinstance(light, dict) else getattr(light, name)


def as_drawn(mesh, normals, normal_field=None):
    """``mesh`` with the vertex normals the frame interpolates (Frame.vertex_normals):
    weighted on the side for per-pixel shading, so OpenGL interpolates the same thing; and
    the normal field the frame evaluates (Frame.normal_field), if any."""
    return SimpleNamespace(positions=mesh.positions, normals=normals, triangles=mesh.triangles,
                           polygons=getattr(mesh, "polygons", None),
                           triangle_polygon=getattr(mesh, "triangle_polygon", None),
                           normal_field=normal_field)


def from_record(record: dict):
    """(frame, mesh, tone) for ``GLReference.set_frame(frame, mesh, **tone)`` built from a
    frame record (``shadelab render --frame-json``) alone: its matrices, camera, light,
    material and mesh, with the record's normals as the vertex normals (and its normal
    field, where it has one: the torus hull's tube), and its tone map."""
    world_from_model, view, projection = (np.array(record[k], float) for k in ("model", "view", "projection"))
    camera = SimpleNamespace(eye_world=np.array(record["eye"], float), projection=record["camera"]["projection"])
    frame = SimpleNamespace(width=record["width"], height=record["height"], world_from_model=world_from_model,
                            view_from_world=view, clip_from_world=projection @ view, camera=camera,
                            light=record["light"], material=record["material"])
    m = record["mesh"]
    mesh = SimpleNamespace(positions=np.array(m["positions"], float), normals=np.array(m["normals"], float),
                           triangles=np.array(m["triangles"], np.int64), polygons=m["polygons"],
                           triangle_polygon=np.array(m["triangle_polygon"], np.int64),
                           normal_field=_field_of(m.get("normal_field"), len(m["triangles"])))
    tone = {"tonemap": record["render"]["tonemap"], "exposure": record["render"]["exposure"]}
    return frame, mesh, tone


def _field_of(field: dict | None, n_triangles: int):
    """A record's mesh.normal_field (frame_record.py: kind "torus_tube", centre, axis,
    major_radius, triangle indices) as the attributes _bind_mesh and set_frame read."""
    if field is None:
        return None
    if field["kind"] != "torus_tube":
        raise ValueError(f"normal_field kind {field['kind']!r}: only 'torus_tube' is drawn here")
    on = np.zeros(n_triangles, bool)
    on[np.asarray(field["triangles"], np.int64)] = True
    return SimpleNamespace(centre=np.array(field["centre"], float), axis=np.array(field["axis"], float),
                           major_radius=float(field["major_radius"]), triangles=on)
