"""The polyhedron as binary glTF (.glb), through trimesh's exporter: Y-up, with the
scene's material as glTF's metallic-roughness PBR.

glTF is +Y up by specification (glTF 2.0, 3.4 "Coordinate System and Units"); the body
stands on its base with the apex along +Z. The proper rotation (x, y, z) -> (x, z, -y),
-90 degrees about X, takes +Z to +Y and keeps handedness, so the base lies in glTF's
x-z plane and the apex points up in three.js or Blender. It is baked into positions and
normals (not a node transform) so that a client that ignores the node graph still sees
the body upright.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..shading.presets import METAL_PRESETS

__all__ = ["PbrMaterial", "GLTF_FROM_MODEL", "glb_bytes"]

# Rows map model (body) coordinates to glTF coordinates: x -> x, z -> y, y -> -z.
GLTF_FROM_MODEL = np.array([[1.0, 0.0, 0.0],
                            [0.0, 0.0, 1.0],
                            [0.0, -1.0, 0.0]])

_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963  # bufferView.target, glTF 2.0 5.11


@dataclass(frozen=True)
class PbrMaterial:
    """glTF's metallic-roughness material made from a scene's material."""

    name: str
    base_color: tuple[float, float, float]
    metallic: float
    roughness: float

    @classmethod
    def from_scene(cls, scene) -> "PbrMaterial":
        """baseColorFactor = diffuse (the renderer's kd, used as linear RGB), metallic 1
        for the metal presets and 0 otherwise, roughnessFactor = roughness unchanged."""
        material = scene.material()
        preset = material.preset
        return cls(name=preset if preset != "none" else "shadelab", base_color=material.diffuse,
                   metallic=1.0 if preset in METAL_PRESETS else 0.0, roughness=material.roughness)


def _set_targets_and_colour(tree: dict, material: PbrMaterial | None) -> None:
    """trimesh's hook on the finished JSON tree. Names each bufferView's target (index or
    vertex data; the validator hints BUFFER_VIEW_TARGET_MISSING without it), and writes
    the base colour exactly: trimesh stores a colour as 8-bit RGBA, which would round
    material.diffuse to 1/255."""
    views, accessors = tree.get("bufferViews", []), tree.get("accessors", [])
    for mesh in tree.get("meshes", []):
        for primitive in mesh["primitives"]:
            if "indices" in primitive:
                views[accessors[primitive["indices"]]["bufferView"]]["target"] = _ELEMENT_ARRAY_BUFFER
            for accessor in primitive["attributes"].values():
                views[accessors[accessor]["bufferView"]]["target"] = _ARRAY_BUFFER
    if material is not None:
        for entry in tree.get("materials", []):
            entry.setdefault("pbrMetallicRoughness", {})["baseColorFactor"] = [*material.base_color, 1.0]


def glb_bytes(positions: np.ndarray, triangles: np.ndarray, normals: np.ndarray | None,
              name: str, material: PbrMaterial | None = None) -> bytes:
    """GLB of one mesh named ``name``: ``positions`` (V, 3) and ``normals`` (V, 3) or None
    in model coordinates (turned to Y-up here), ``triangles`` (T, 3) counter-clockwise
    outside. Without normals a client computes flat ones (glTF 2.0, 3.7.2.1)."""
    import trimesh
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    visual = None
    if material is not None:
        visual = TextureVisuals(material=PBRMaterial(name=material.name, baseColorFactor=[*material.base_color, 1.0],
                                                     metallicFactor=float(material.metallic),
                                                     roughnessFactor=float(material.roughness)))
    kwargs = {} if normals is None else {"vertex_normals": normals @ GLTF_FROM_MODEL.T}
    body = trimesh.Trimesh(positions @ GLTF_FROM_MODEL.T, triangles, visual=visual, process=False, **kwargs)
    scene = trimesh.Scene()
    scene.add_geometry(body, geom_name=name, node_name=name)
    return trimesh.exchange.gltf.export_glb(scene, include_normals=normals is not None,
                                            tree_postprocessor=lambda tree: _set_targets_and_colour(tree, material))
