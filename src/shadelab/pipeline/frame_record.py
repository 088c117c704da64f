"""What a frame was made of, as plain JSON data, so any other renderer can reproduce it.

clip = projection @ view @ model @ [x, y, z, 1]; NDC in [-1, 1]^3; window
x = (x_ndc + 1) / 2 * width, y = (1 - y_ndc) / 2 * height (row 0 at the top), pixel
centres at +0.5. Matrices are row-major nested lists. A model file's frame (material.model
= "user") also holds "model_file": the file's source text, its sha256 and every
parameter's value (docs/user-models.md: redrawing it elsewhere). A mesh with a normal
field (the torus hull's tube: geometry/normal_field.py) holds it as mesh.normal_field:
kind "torus_tube", model-space centre, unit axis, major_radius R, and the triangles it
covers; per pixel, those triangles' normal at model point p is g - R q / |q| (g = p -
centre, q = g - (g . axis) axis), not the interpolated one."""
from __future__ import annotations

from dataclasses import asdict

from .frame import INTERPOLATIONS

__all__ = ["frame_record"]


def _plain(v):
    return v.tolist() if hasattr(v, "tolist") else (list(v) if isinstance(v, tuple) else v)


def _model_file(material) -> dict:
    """{"model_file": ...} for a model file's frame (usermodel.record: its text, sha256 and
    every parameter's value), so that the frame is redrawn without the file; else {}."""
    if material.model != "user":
        return {}
    from ..usermodel.record import model_file_record

    return {"model_file": model_file_record(material)}


def frame_record(frame) -> dict:
    """The record of a Frame (Renderer.frame: the whole frame, even if drawn in tiles)."""
    mesh = frame.mesh.mesh
    cam = frame.camera
    settings = frame.settings
    return {
        "width": frame.width,
        "height": frame.height,
        "model": frame.world_from_model.tolist(),
        "view": frame.view_from_world.tolist(),
        "projection": frame.clip_from_view.tolist(),
        "camera": {"projection": cam.projection, "fov": cam.fov, "distance": cam.distance,
                   "near": cam.near, "far": cam.far, "aspect": cam.aspect},
        "eye": cam.eye_world.tolist(),
        "light": {k: _plain(getattr(frame.light, k)) for k in ("position", "ambient", "diffuse", "specular")},
        "material": {k: _plain(v) for k, v in asdict(frame.material).items()},
        **_model_file(frame.material),
        "render": {"shading": INTERPOLATIONS[settings.interpolation],
                   "side_interpolation": settings.side_interpolation, "mode": settings.mode,
                   "tonemap": settings.tonemap, "exposure": settings.exposure, "srgb": settings.srgb,
                   "ssaa": settings.ssaa, "cull": settings.cull, "background": _plain(settings.background),
                   "show": settings.show, "show_scale": settings.show_scale, "legend": settings.legend},
        "mesh": {
            "positions": mesh.positions.tolist(),
            "normals": frame.vertex_normals.tolist(),  # as interpolated: OpenGL draws the same
            "triangles": mesh.triangles.tolist(),
            "polygons": [p.tolist() for p in mesh.polygons],
            "triangle_polygon": mesh.triangle_polygon.tolist(),
            **({} if frame.normal_field is None else {"normal_field": frame.normal_field.record()}),  # as evaluated
        },
    }
