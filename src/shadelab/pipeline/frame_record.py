"""What a frame was made of, as plain JSON data, so any other renderer can reproduce it.

clip = projection @ view @ model @ [x, y, z, 1]; NDC in [-1, 1]^3; window
x = (x_ndc + 1) / 2 * width, y = (1 - y_ndc) / 2 * height (row 0 at the top), pixel
centres at +0.5. Matrices are row-major nested lists."""
from __future__ import annotations

from .renderer import vertex_normals

__all__ = ["frame_record"]


def frame_record(renderer, scene) -> dict:
    """The record of the renderer's last frame of ``scene``."""
    with renderer.lock:  # the frame and its mesh from the same moment, whichever thread asks
        frame = renderer.frame_for(scene)  # the whole frame, even if it was drawn in tiles
        mesh = renderer.mesh
    cam = frame.camera
    return {
        "width": frame.width,
        "height": frame.height,
        "model": frame.world_from_model.tolist(),
        "view": frame.view_from_world.tolist(),
        "projection": frame.clip_from_view.tolist(),
        "camera": {"projection": cam.projection, "fov": cam.fov, "distance": cam.distance,
                   "near": cam.near, "far": cam.far, "aspect": cam.aspect},
        "eye": cam.eye_world.tolist(),
        "light": {k: list(v) for k, v in frame.light.items()},
        "material": {k: (list(v) if isinstance(v, tuple) else v) for k, v in frame.material.items()}
        | {"preset": scene["material.preset"]},
        "render": {k: (list(scene[f"render.{k}"]) if k == "background" else scene[f"render.{k}"])
                   for k in ("shading", "side_interpolation", "mode", "tonemap", "exposure", "srgb", "ssaa", "cull",
                             "background")},
        "mesh": {
            "positions": mesh.positions.tolist(),
            "normals": vertex_normals(mesh, scene).tolist(),  # as interpolated: OpenGL draws the same
            "triangles": mesh.triangles.tolist(),
            "polygons": [p.tolist() for p in mesh.polygons],
            "triangle_polygon": mesh.triangle_polygon.tolist(),
        },
    }
