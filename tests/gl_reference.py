"""The same frame through OpenGL 4.5 on Mesa's llvmpipe (moderngl, standalone EGL context):
the strongest CPU rasterizer there is, as a yardstick for speed and a second opinion on the
image. A test oracle (tests/test_llvmpipe_agreement.py) and the benchmark's yardstick
(benchmarks/bench_llvmpipe.py); shadelab itself never imports this.

It draws exactly the triangles shadelab draws, with the matrices of shadelab's Frame, and
lights them per pixel with the same formulas (a GLSL port of shading/models.py)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

__all__ = ["GLReference", "from_record", "as_drawn"]

_VERTEX = """
#version 330
uniform mat4 world_from_model;
uniform mat4 clip_from_world;
uniform mat3 normal_from_model;
in vec3 in_position;
in vec3 in_normal;
out vec3 p_world;
out vec3 n_world;
void main() {
    vec4 p = world_from_model * vec4(in_position, 1.0);
    p_world = p.xyz;
    n_world = normal_from_model * in_normal;
    gl_Position = clip_from_world * p;
}
"""

_FRAGMENT = """
#version 330
const float PI = 3.14159265358979;
const float M_MIN = 1e-3;
const float S_MAX = 1e30;
uniform vec3 eye, view_dir, light_pos, Ia, Id, Is, ka, kd, ks;
uniform float shininess, blinn_shininess, roughness, f0;
uniform int model, dist, geom, fres, norm_mode, ortho, tonemap;
uniform float exposure_gain;
in vec3 p_world;
in vec3 n_world;
out vec4 colour;

float d_term(float c, float m) {
    if (c <= 0.0) return 0.0;
    float m2 = max(m, M_MIN) * max(m, M_MIN);
    float c2 = c * c;
    if (dist == 1) { float t = (m2 - 1.0) * c2 + 1.0; return m2 / (PI * t * t); }
    float k = norm_mode == 1 ? PI : 4.0;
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
    if (model == 1) return pow(max(0.0, dot(2.0 * nl * n - l, v)), shininess);
    vec3 hs = l + v;
    vec3 h = dot(hs, hs) < 1e-30 ? n : normalize(hs);
    float nh = dot(n, h);
    if (model == 2) return pow(max(0.0, nh), blinn_shininess);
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
void main() {
    vec3 n = normalize(n_world);
    vec3 l = normalize(light_pos - p_world);
    vec3 v = ortho == 1 ? view_dir : normalize(eye - p_world);  // orthographic: V is constant
    float nl = dot(n, l);
    float s = nl > 0.0 ? spec(n, l, v) : 0.0;
    colour = vec4(tone_map(ka * Ia + kd * Id * max(0.0, nl) + ks * Is * s), 1.0);
}
"""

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
        if self._mesh is mesh:
            return
        vertices = np.hstack([mesh.positions, mesh.normals]).astype("f4")
        vbo = self.ctx.buffer(vertices.tobytes())
        ibo = self.ctx.buffer(mesh.triangles.astype("i4").tobytes())
        self._vao = self.ctx.vertex_array(self.program, [(vbo, "3f 3f", "in_position", "in_normal")],
                                          index_buffer=ibo)
        self._mesh = mesh

    def _bind_size(self, width, height):
        if self._size == (width, height):
            return
        colour = self.ctx.renderbuffer((width, height), components=4)
        depth = self.ctx.depth_renderbuffer((width, height))
        self._fbo = self.ctx.framebuffer(color_attachments=[colour], depth_attachment=depth)
        self._size = (width, height)

    def set_frame(self, frame, mesh=None, cull: bool | None = None, tonemap: str | None = None,
                  exposure: float | None = None):
        """Upload the mesh (once) and every uniform of ``frame``: a shadelab Frame (its mesh
        with the normals it interpolates, its culling and tone map), or a frame built from a
        record (from_record) with its mesh and tone given; explicit arguments win."""
        import moderngl

        settings = getattr(frame, "settings", None)
        if mesh is None:  # one drawn mesh per (mesh, normals): uploaded once, not every frame
            key = (id(frame.mesh.mesh), id(frame.vertex_normals))
            if getattr(self, "_drawn_key", None) != key:
                self._drawn_key, self._drawn = key, as_drawn(frame.mesh.mesh, frame.vertex_normals)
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
        for uniform, choices in _CODES.items():
            p[uniform].value = choices.index(_light(mat, _MATERIAL_KEY[uniform]))
        self.ctx.enable(moderngl.DEPTH_TEST)
        if cull:
            self.ctx.enable(moderngl.CULL_FACE)
        else:
            self.ctx.disable(moderngl.CULL_FACE)

    def draw(self, background) -> np.ndarray:
        """Draw and read back: the timed part."""
        self._fbo.use()
        self._fbo.clear(*background, 1.0, depth=1.0)
        self._vao.render()
        w, h = self._size
        data = self._fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]  # GL rows start at the bottom


def _light(light, name):
    """A field of the Frame's Light or Material, or of a record's light or material table."""
    return light[name] if isinstance(light, dict) else getattr(light, name)


def as_drawn(mesh, normals):
    """``mesh`` with the vertex normals the frame interpolates (Frame.vertex_normals):
    weighted on the side for per-pixel shading, so OpenGL interpolates the same thing."""
    return SimpleNamespace(positions=mesh.positions, normals=normals, triangles=mesh.triangles)


def from_record(record: dict):
    """(frame, mesh, tone) for ``GLReference.set_frame(frame, mesh, **tone)`` built from a
    frame record (``shadelab render --frame-json``) alone: its matrices, camera, light,
    material and mesh, with the record's normals as the vertex normals, and its tone map."""
    world_from_model, view, projection = (np.array(record[k], float) for k in ("model", "view", "projection"))
    camera = SimpleNamespace(eye_world=np.array(record["eye"], float), projection=record["camera"]["projection"])
    frame = SimpleNamespace(width=record["width"], height=record["height"], world_from_model=world_from_model,
                            view_from_world=view, clip_from_world=projection @ view, camera=camera,
                            light=record["light"], material=record["material"])
    m = record["mesh"]
    mesh = SimpleNamespace(positions=np.array(m["positions"], float), normals=np.array(m["normals"], float),
                           triangles=np.array(m["triangles"], np.int64))
    tone = {"tonemap": record["render"]["tonemap"], "exposure": record["render"]["exposure"]}
    return frame, mesh, tone
