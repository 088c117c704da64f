"""The grader's corpus: known mistakes rendered by the INDEPENDENT OpenGL replay
(gl_reference.py, the mistakes injected in its GLSL or in what it draws), never by the
code under test, and diagnosed by shadelab's grader (shadelab.grade). Shared by
tests/test_grade_corpus.py and benchmarks/grade_corpus.py.

Each scene is lit from the side, so that part of the visible body is unlit (where a
missing max(0, N.L), a reversed light or flipped normals show), sRGB-encoded (so that
sRGB missing is a mistake there), and drawn per pixel.
"""
from __future__ import annotations

import json

import numpy as np

from gl_reference import MISTAKE_FLAGS, from_record, srgb_encode

from shadelab import Scene
from shadelab.pipeline.frame_record import frame_record

SIZE = {"render.width": 200, "render.height": 150}

_BASE = {**SIZE, "render.srgb": True, "render.shading": "phong", "camera.distance": 4.2,
         "material.ambient": [0.35, 0.35, 0.35]}  # the unlit side above black: its changes show

SCENES = [  # (id, changes to the default scene); each shows at least 12 of the mistakes
    ("blinn-red-side", {"material.model": "blinn_phong", "material.preset": "plastic_red", "material.shininess": 8.0,
                        "light.position": [3.0, 1.0, 1.0]}),
    ("blinn-white-left", {"material.model": "blinn_phong", "material.preset": "plastic_white",
                          "material.shininess": 8.0, "light.position": [-2.5, 2.0, 0.5],
                          "object.rotation": [-60.0, -20.0, -30.0]}),
    ("blinn-cyan-ortho-behind", {"material.model": "blinn_phong", "material.preset": "plastic_cyan",
                                 "material.shininess": 3.0, "camera.projection": "orthographic",
                                 "light.position": [2.5, -1.5, -0.5], "object.rotation": [-50.0, -10.0, 120.0]}),
    ("phong-red-side", {"material.model": "phong", "material.preset": "plastic_red", "material.shininess": 6.0,
                        "light.position": [3.0, 1.5, 0.5]}),
    ("phong-copper-tilted", {"material.model": "phong", "material.preset": "copper", "material.shininess": 20.0,
                             "light.position": [-2.0, 0.5, 2.5], "object.rotation": [-100.0, 30.0, 10.0]}),
    ("phong-white-wide", {"material.model": "phong", "material.preset": "plastic_white", "material.shininess": 5.0,
                          "body.a": 1.4, "body.b": 0.5, "light.position": [0.5, 3.0, 0.5],
                          "object.rotation": [-80.0, 0.0, 30.0]}),
    ("ct-gold-ggx", {"material.model": "cook_torrance", "material.preset": "gold", "material.distribution": "ggx",
                     "light.position": [2.5, 2.0, 1.5]}),
    ("ct-silver-physical", {"material.model": "cook_torrance", "material.preset": "silver",
                            "material.normalization": "physical", "light.position": [-2.5, 1.5, 1.5],
                            "object.rotation": [-65.0, 15.0, -40.0]}),
    ("ct-copper-ggx-smith", {"material.model": "cook_torrance", "material.preset": "copper",
                             "material.distribution": "ggx", "material.geometry": "smith",
                             "material.fresnel": "schlick_vh", "light.position": [3.0, -1.0, 2.0],
                             "object.rotation": [-40.0, -20.0, 80.0]}),
    ("ct-brass-physical-ortho", {"material.model": "cook_torrance", "material.preset": "brass",
                                 "material.normalization": "physical", "material.distribution": "ggx",
                                 "camera.projection": "orthographic", "light.position": [-2.0, -0.5, 2.5],
                                 "object.rotation": [-75.0, 5.0, 160.0]}),
]


def scene_of(changes: dict) -> Scene:
    scene = Scene.default().updated(changes)  # the preset first, then the base's overrides
    return scene.updated(_BASE)


def record_text(renderer, scene: Scene, mistake: str | None) -> str:
    """The frame record (JSON text) that OpenGL draws for ``scene`` with ``mistake`` made:
    shadelab's frame of the scene, or for the two mistakes of geometry the frame of the
    other body (its polyhedron is shadelab's tessellation of the changed scene, what is
    drawn; the drawing is OpenGL's)."""
    if mistake == "tessellation_too_coarse":
        renderer.render(scene)
        n = renderer.mesh.segments
        renderer.render(scene.updated({"tessellation.segments": max(3, n // 4)}))
    elif mistake == "other_side_kept":
        a, b, c, d = scene["body.plane"]  # the cone on the apex's side of the plane
        side = 1.0 if c * scene["body.height"] + d > 0 else -1.0
        renderer.render(scene.updated({"body.kind": "cone", "body.planes": [[-side * a, -side * b, -side * c,
                                                                               -side * d]]}))
    else:
        renderer.render(scene)
    return json.dumps(frame_record(renderer.frame))


def gl_image(gl, renderer, scene: Scene, mistake: str | None, shift=(0.0, 0.0), records: dict | None = None
             ) -> np.ndarray:
    """The scene drawn by OpenGL from shadelab's frame record, with ``mistake`` made (None:
    correctly); ``shift``: the whole picture moved by (dx, dy) pixels (right, down), as a
    renderer with other pixel-centre or raster conventions would draw it. ``records``: the
    record texts already made, by (scene, mistake); a shift changes only what OpenGL
    draws, so the shifts of one scene share them."""
    # The scene's values themselves as the key (its TOML text, commented by tomlkit, cost
    # 7 ms a call, some 400 calls a corpus run).
    key = (repr(sorted(scene.values.items())), mistake)
    if records is None or key not in records:
        text = record_text(renderer, scene, mistake)
        if records is not None:
            records[key] = text
    record = json.loads(records[key] if records is not None else text)
    frame, mesh, tone = from_record(record)
    srgb = bool(scene["render.srgb"])
    bg = np.asarray(scene["render.background"], float)
    options = dict(tone, srgb_count=int(srgb))
    clear = srgb_encode(bg) if srgb else bg
    if mistake in MISTAKE_FLAGS:
        options["flags"] = MISTAKE_FLAGS[mistake]
    elif mistake == "phong_blinn_swapped":
        m = frame.material  # the record's table; the swapped model keeps the same exponent
        frame.material = (dict(m, model="blinn_phong", blinn_shininess=m["shininess"]) if m["model"] == "phong"
                          else dict(m, model="phong", shininess=m["blinn_shininess"]))
    elif mistake == "phong_exponent_for_blinn":
        frame.material = dict(frame.material, blinn_shininess=frame.material["blinn_shininess"] / 4.0)
    elif mistake == "ct_other_normalisation":
        other = "text" if frame.material["normalization"] == "physical" else "physical"
        frame.material = dict(frame.material, normalization=other)
    elif mistake == "vertex_lighting":
        options["lighting"] = "gouraud"
    elif mistake == "flat_shading":
        options["lighting"] = "flat"
    elif mistake == "srgb_missing":
        options["srgb_count"], clear = 0, bg
    elif mistake == "srgb_twice":
        options["srgb_count"] = int(srgb) + 1
    elif mistake == "back_faces_drawn":
        options["front_face"] = "cw"
    elif mistake not in (None, "tessellation_too_coarse", "other_side_kept"):
        raise KeyError(mistake)
    if shift != (0.0, 0.0):
        ndc = np.eye(4)
        ndc[0, 3], ndc[1, 3] = 2.0 * shift[0] / record["width"], -2.0 * shift[1] / record["height"]
        frame.clip_from_world = ndc @ frame.clip_from_world
    gl.set_frame(frame, mesh, **options)
    return gl.draw(clear).copy()


_METRICS = (("flip", 4), ("ciede2000", 4), ("share_beyond", 8), ("rms", 4))


def _measures(reference, image, regions) -> dict:
    from shadelab.grade.measure import measure

    return {metric: measure(metric, reference, image, regions, level) for metric, level in _METRICS}


def _fails(reference, image, regions) -> bool:
    """Whether any metric exceeds its threshold inside or outside: the cheap metrics
    first, and ꟻLIP (most of the time) only where they all pass; the same answer as
    measuring all four."""
    from shadelab.grade.measure import measure

    for metric, level in reversed(_METRICS):
        m = measure(metric, reference, image, regions, level)
        if m.inside > THRESHOLDS[metric] or m.outside > THRESHOLDS[metric]:
            return True
    return False


def right(case: dict) -> bool:
    """The injected mistake named first, or drawn by this scene as exactly the same image
    as the one named first (the grader then names both)."""
    return case["named"] == case["mistake"] or case["mistake"] in case["tied"]


class Shared:
    """What runs of the corpus at different shifts can share: the references (with their
    variants) and the frame records OpenGL draws; neither depends on the shift."""

    def __init__(self):
        from shadelab.grade.reference import ReferenceMaker

        self.maker = ReferenceMaker()
        self.records: dict = {}


def run_corpus(gl, scene_ids=None, shift=(0.0, 0.0), shared: Shared | None = None):
    """[{scene, mistake, named, distance, runner_up, failed}] for every mistake the grader
    applies to each scene, and [{scene, passed, values}] for the correct GL renders, graded
    under every metric at the example rubric's thresholds. ``shift``: see gl_image;
    ``shared``: references and records kept from an earlier run (a new one if None)."""
    from shadelab.grade.measure import regions_of
    from shadelab.grade.run import diagnose

    shared = shared or Shared()
    maker, records = shared.maker, shared.records
    renderer = maker.renderer
    cases, correct = [], []
    for sid, changes in SCENES:
        if scene_ids is not None and sid not in scene_ids:
            continue
        scene = scene_of(changes)
        ref = maker.reference(scene, scene["render.width"], scene["render.height"])
        regions = regions_of(ref.mask)
        good = gl_image(gl, renderer, scene, None, shift, records)
        values = _measures(ref.image, good, regions)
        ok = all(m.inside <= THRESHOLDS[k] and m.outside <= THRESHOLDS[k] for k, m in values.items())
        correct.append({"scene": sid, "passed": ok,
                        "values": {k: (m.inside, m.outside) for k, m in values.items()}})
        for name in ref.variants():
            image = gl_image(gl, renderer, scene, name, shift, records)
            diagnosis = diagnose(ref, image)
            named = diagnosis.closest
            cases.append({"scene": sid, "mistake": name, "named": named[0] if named else None,
                          "tied": diagnosis.tied,
                          "distance": named[2] if named else None,
                          "runner_up": diagnosis.ranked[1][:3:2] if len(diagnosis.ranked) > 1 else None,
                          "failed": _fails(ref.image, image, regions)})
    return cases, correct


# The example rubric's thresholds (examples/grading/rubric.toml), share_beyond at 8 levels.
THRESHOLDS = {"flip": 0.05, "ciede2000": 2.0, "share_beyond": 0.01, "rms": 4.0}
