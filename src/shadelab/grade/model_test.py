"""A model test: the student's model file (issue 34) drawn in the rubric's scene in place
of its built-in model, by shadelab's own pipeline, and held against the built-in model's
reference: the image (the test's metric, as an image test) and S at every pixel of the
body, from the float buffers of both frames (the probe's numbers).

Both images come from the same renderer and the same pixels, so nothing but the model
differs: the defaults ask for the same image within a level (``rubric.MODEL_*``), and a
failure says where S differs most, with the directions there, and which known mistake
the picture looks like (run.diagnose, as for an image test).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..top_level_check import run_top_level
from .submission import SubmissionProblem, check_file

__all__ = ["StudentModel", "student_model", "compare_s", "SComparison"]


@dataclass(frozen=True)
class StudentModel:
    scene: object  # the rubric's scene with the student's file as its model, at the test's size
    image: np.ndarray  # (H, W, 3) uint8, drawn by the reference's renderer
    buffers: dict  # its float buffers (one sample per pixel), for S


def _named(message: str, path: Path, name: str) -> str:
    """The loader's "file:line: reason" with the submission's own name for the file."""
    return message.replace(str(path), name)


def student_model(spec, folder: Path, maker, width: int, height: int) -> StudentModel:
    """The student's file drawn in the test's scene; SubmissionProblem (with the file's
    line where the loader names one) when it cannot be."""
    from ..pipeline.renderer import FrameRequest
    from ..usermodel import UserModelError

    path = (folder / spec.submission).resolve()
    check_file(path, "model file")
    reason = run_top_level(path)  # an endless loop or a crash where it is imported: the child's
    if reason is not None:
        raise SubmissionProblem(f"{spec.submission}:0: {reason}")
    changes = {"material.model": "user", "material.user_model": str(path), "render.width": width,
               "render.height": height}
    changes |= {f"material.user.{k}": v for k, v in spec.user}
    try:
        scene = spec.scene.updated(changes)
        r = maker.renderer
        image = r.render(scene).copy()
        result = r.render_frame(r.frame_for(scene.updated({"render.ssaa": 1})), FrameRequest(buffers=True))
    except UserModelError as e:  # "file:line: reason", naming the submission as the rubric does
        raise SubmissionProblem(f"{spec.submission}:{e.line}: {e.reason}") from None
    except SceneError as e:
        raise SubmissionProblem(_named(str(e), path, spec.submission)) from None
    except Exception as e:  # noqa: BLE001 - whatever the student's code does is its test's failure
        raise SubmissionProblem(f"{spec.submission}:0: drawing it failed ({e.__class__.__name__}: "
                                f"{_named(str(e), path, spec.submission)[:300]})") from None
    return StudentModel(scene, image, result.buffers)


@dataclass(frozen=True)
class SComparison:
    passed: bool
    worst: float  # the largest |S - S_ref| over the body's pixels
    allowed: float  # s_rtol x the reference's peak S
    peak: float
    pixels: int
    at: dict  # the worst pixel: x, y, the dot products, both S
    line: str


def compare_s(reference_buffers: dict, student_buffers: dict, s_rtol: float) -> SComparison:
    """S of the student's frame against the reference's at every pixel both cover (the same
    geometry: the same pixels, so S of one direction pair against S of the same pair)."""
    mask = np.asarray(reference_buffers["mask"], bool) & np.asarray(student_buffers["mask"], bool)
    ref = np.asarray(reference_buffers["S"], np.float64)
    got = np.asarray(student_buffers["S"], np.float64)
    pixels = int(mask.sum())
    if not pixels:
        return SComparison(True, 0.0, 0.0, 0.0, 0, {}, "S not compared: the body covers no pixel.")
    peak = float(np.abs(ref[mask]).max())
    allowed = s_rtol * max(peak, 1e-12)
    bad = ~np.isfinite(got) & mask
    diff = np.where(mask, np.abs(np.nan_to_num(got, nan=np.inf, posinf=np.inf, neginf=np.inf) - ref), -1.0)
    index = int(np.argmax(diff))
    y, x = divmod(index, ref.shape[1])
    worst = float(diff[y, x])
    at = {"x": x, "y": y, "S": float(got[y, x]) if np.isfinite(got[y, x]) else None, "S_reference": float(ref[y, x])}
    for key in ("n_dot_l", "n_dot_v", "n_dot_h"):
        at[key] = float(reference_buffers[key][y, x])
    where = (f"pixel ({x}, {y}), where n·l = {at['n_dot_l']:.3f}, n·v = {at['n_dot_v']:.3f}, "
             f"n·h = {at['n_dot_h']:.3f}")
    if bad.any():
        line = (f"S is not a finite number at {int(bad.sum())} of the body's {pixels} pixels, the first at {where}: "
                f"the reference's S there is {at['S_reference']:.4g}.")
        return SComparison(False, float("inf"), allowed, peak, pixels, at, line)
    passed = worst <= allowed
    hint = ""
    if not passed and at["n_dot_l"] <= 0.0 and at["S_reference"] == 0.0:
        hint = " The light is behind the surface there: is a max(0, ·) or an n·l > 0 test missing?"
    line = (f"S against the reference's at the body's {pixels} pixels: largest difference {worst:.4g} "
            f"({'<=' if passed else '>'} {allowed:.4g}, {s_rtol:g} of the peak {peak:.4g}), at {where}: "
            f"yours {at['S']:.4g}, the reference's {at['S_reference']:.4g}.{hint}")
    return SComparison(passed, worst, allowed, peak, pixels, at, line)
