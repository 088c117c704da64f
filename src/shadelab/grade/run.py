"""Running a rubric's tests on a submission folder: one TestResult per test, whatever
the files hold (a missing, broken or wrong-sized file fails its test, with the reason)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .measure import forgiving_distance, measure, regions_of
from .mistakes import mistake_named
from .reference import ReferenceMaker
from .rubric import Rubric, TestSpec
from .submission import SubmissionProblem, read_image, read_mesh

__all__ = ["TestResult", "GradeResult", "grade", "diagnose", "Diagnosis"]

METRIC_NAMES = {"flip": "mean ꟻLIP", "ciede2000": "mean CIEDE2000", "share_beyond": "share of pixels beyond",
                "rms": "RMS (levels)"}


@dataclass(frozen=True)
class Diagnosis:
    """The known mistakes nearest the submission: (name, title, distance in levels), nearest
    first, and the reference's own distance."""

    ranked: tuple[tuple[str, str, float], ...]
    reference_distance: float
    tied: tuple[str, ...] = ()  # the names whose variants are the same image as the closest one

    @property
    def closest(self) -> tuple[str, str, float] | None:
        return self.ranked[0] if self.ranked else None


@dataclass
class TestResult:
    __test__ = False

    spec: TestSpec
    passed: bool
    score: float
    output: str
    values: dict = field(default_factory=dict)  # the numbers, JSON-ready
    diagnosis: Diagnosis | None = None
    images: dict = field(default_factory=dict)  # for the HTML report: reference, submission, maps
    probes: list = field(default_factory=list)  # probe records of the reference at the worst pixels

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass
class GradeResult:
    rubric: Rubric
    tests: list[TestResult]
    seconds: float

    @property
    def score(self) -> float:
        return float(sum(t.score for t in self.tests))

    @property
    def all_passed(self) -> bool:
        return all(t.passed for t in self.tests)


def diagnose(reference, submission: np.ndarray) -> Diagnosis:
    """Rank the known mistakes (the reference's variants) by forgiving_distance to the
    submission; a variant the scene cannot tell from the reference (under 0.05 levels
    apart) is left out, as it names nothing."""
    ref_d = forgiving_distance(reference.image, submission)
    ranked, images = [], reference.variants()
    shown = reference.shown_variants(VISIBLE, forgiving_distance)
    for name, image in images.items():
        if image.shape != submission.shape or name not in shown:
            continue
        ranked.append((name, mistake_named(name).title, forgiving_distance(image, submission)))
    ranked.sort(key=lambda r: r[2])
    tied = tuple(n for n, _, _ in ranked[1:] if np.array_equal(images[n], images[ranked[0][0]])) if ranked else ()
    return Diagnosis(tuple(ranked), ref_d, tied)


VISIBLE = 0.01  # levels: a variant closer than this to the reference is not a mistake this scene can show


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _image_test(spec: TestSpec, folder: Path, maker: ReferenceMaker, keep_images: bool) -> TestResult:
    try:
        image = read_image(folder / spec.submission)
    except SubmissionProblem as e:
        return TestResult(spec, False, 0.0, f"FAIL: {e}.")
    w, h = spec.scene["render.width"], spec.scene["render.height"]
    if image.shape[:2] != (h, w):
        return TestResult(spec, False, 0.0, f"FAIL: the image {spec.submission!r} is {image.shape[1]} x "
                          f"{image.shape[0]} pixels; this test's scene is {w} x {h} (render.width x "
                          "render.height): render it at that size.")
    return _judge_image(spec, image, maker.reference(spec.scene, w, h), keep_images)


def _model_test(spec: TestSpec, folder: Path, maker: ReferenceMaker, keep_images: bool) -> TestResult:
    """The student's model file drawn in the scene in place of its built-in model
    (grade/model_test.py): judged as an image test, and S pixel by pixel."""
    from .model_test import compare_s, student_model

    w, h = spec.scene["render.width"], spec.scene["render.height"]
    try:
        student = student_model(spec, Path(folder), maker, w, h)
    except SubmissionProblem as e:
        return TestResult(spec, False, 0.0, f"FAIL: {e}")
    ref = maker.reference(spec.scene, w, h)
    s = compare_s(ref.buffers, student.buffers, spec.s_rtol)
    extra = {"s_max_difference": s.worst if s.worst != float("inf") else None, "s_allowed": s.allowed,
             "s_peak": s.peak, "s_worst_pixel": s.at}
    return _judge_image(spec, student.image, ref, keep_images, s_line=s.line, s_passed=s.passed, extra=extra)


def _judge_image(spec: TestSpec, image: np.ndarray, ref, keep_images: bool, s_line: str = "", s_passed: bool = True,
                 extra: dict | None = None) -> TestResult:
    """An image against its reference by the test's metric, inside and outside the body;
    a failure ranks the known mistakes. A model test adds its S comparison (``s_line``)."""
    regions = regions_of(ref.mask)
    m = measure(spec.metric, ref.image, image, regions, spec.level)
    image_passed = m.inside <= spec.threshold and m.outside <= spec.outside_threshold
    passed = image_passed and s_passed
    what = METRIC_NAMES[spec.metric] + (f" {spec.level} levels" if spec.metric == "share_beyond" else "")
    values = {"metric": spec.metric, "inside": m.inside, "outside": m.outside, "threshold": spec.threshold,
              "outside_threshold": spec.outside_threshold, "inside_pixels": m.inside_pixels,
              "outside_pixels": m.outside_pixels}
    values.update(extra or {})
    lines = [f"{'PASS' if passed else 'FAIL'}: {what} inside the body {_fmt(m.inside)} "
             f"({'<=' if m.inside <= spec.threshold else '>'} {_fmt(spec.threshold)}), outside it "
             f"{_fmt(m.outside)} ({'<=' if m.outside <= spec.outside_threshold else '>'} "
             f"{_fmt(spec.outside_threshold)}); {m.inside_pixels} pixels inside, {m.outside_pixels} outside, "
             "the one-pixel band along the silhouette not counted."]
    if s_line:
        lines.append(s_line)
    diagnosis = None
    if not image_passed:
        diagnosis = diagnose(ref, image)
        values["reference_distance"] = diagnosis.reference_distance
        if diagnosis.closest:
            name, title, d = diagnosis.closest
            values["closest_mistake"] = name
            values["closest_mistake_distance"] = d
            if diagnosis.tied:
                title += " (this scene draws exactly the same image for " + ", ".join(diagnosis.tied) + ")"
            lines.append(f"Closest known mistake: {title} [{name}], {_fmt(d)} levels from your image "
                         f"(the correct image is {_fmt(diagnosis.reference_distance)} levels from it; mean "
                         "level difference, a one-pixel shift forgiven).")
            others = ", ".join(f"{n} {_fmt(x)}" for n, _, x in diagnosis.ranked[1:4])
            if others:
                lines.append(f"Next: {others}.")
    result = TestResult(spec, passed, spec.points if passed else 0.0, "\n".join(lines), values, diagnosis)
    if keep_images:
        from ..analysis.compare import difference_levels, flip_error

        result.images = {"reference": ref.image, "submission": image,
                         "difference": difference_levels(ref.image, image),
                         "flip": m.map if spec.metric == "flip" else flip_error(ref.image, image)[0],
                         "inside": regions.inside}
        result.probes = _worst_probes(ref, m.map, regions.inside)
    return result


def _worst_probes(ref, error: np.ndarray, inside: np.ndarray, count: int = 5) -> list[dict]:
    """The reference's probe records at the ``count`` pixels inside the body where the error is largest."""
    from ..probe import probe_record

    if not inside.any():
        return []
    scores = np.where(inside, error, -np.inf).ravel()
    order = np.argsort(scores)[::-1][:count]
    result = ref.context and ref.result  # the one pass with the buffers that the probe reads
    records = []
    for idx in order:
        if not math.isfinite(scores[idx]):
            break
        y, x = divmod(int(idx), error.shape[1])
        record = probe_record(result, x, y)
        record["error"] = float(error[y, x])
        records.append(record)
    return records


def _mesh_test(spec: TestSpec, folder: Path) -> TestResult:
    import trimesh

    from ..solid import body_of
    from .mesh_distance import mesh_distance

    try:
        vertices, faces = read_mesh(folder / spec.submission)
    except SubmissionProblem as e:
        return TestResult(spec, False, 0.0, f"FAIL: {e}.")
    body = body_of(spec.scene)  # any kind: the distance is measured against its own fine polyhedron
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    # trimesh's checks use absolute tolerances; look at the mesh scaled to about unit size.
    extent = float(np.abs(vertices).max()) or 1.0
    unit = trimesh.Trimesh(vertices * 2.0 ** -round(math.log2(extent)), faces, process=False)
    watertight, convex = bool(unit.is_watertight), bool(unit.is_convex)
    euler = int(unit.euler_number)
    volume = float(mesh.volume) if watertight else float("nan")
    exact = body.volume()
    true_volume = float(exact) if exact is not None else None
    distance = mesh_distance(body, vertices, faces, spec.tolerance)
    problems = []
    if not watertight:
        problems.append("not watertight (some edge does not join exactly two triangles)")
    if not convex:
        problems.append("not convex")
    if distance.two_sided > spec.tolerance:
        problems.append(f"two-sided distance {_fmt(distance.two_sided)} > tolerance {_fmt(spec.tolerance)}")
    rel = (volume - true_volume) / true_volume if watertight and true_volume else None  # signed
    if spec.volume_rtol is not None and (rel is None or abs(rel) > spec.volume_rtol):
        problems.append("volume not measurable (open mesh)" if rel is None else
                        f"volume off by {rel:+.3%} (more than {spec.volume_rtol:.3%})")
    passed = not problems
    lines = [("PASS" if passed else "FAIL: " + "; ".join(problems)) + ".",
             f"Two-sided distance to the true body {_fmt(distance.two_sided)} (model units; tolerance "
             f"{_fmt(spec.tolerance)}): your surface to the true one {_fmt(distance.student_to_true)} at "
             f"{distance.student_points} points, the true surface to yours {_fmt(distance.true_to_student)} at "
             f"{distance.true_points} points (every vertex of the body's polyhedron, on its rims, included); "
             f"measured densely at these points, so a lower bound, short by at most about the spacing "
             f"{_fmt(distance.spacing)} away from the rims; the true surface stood in for by the body's own "
             f"polyhedron within {_fmt(distance.fine)} of it.",
             f"Watertight: {'yes' if watertight else 'no'}; convex: {'yes' if convex else 'no'}; Euler "
             f"characteristic V - E + F = {euler} (2 for a closed polyhedron); "
             + (f"volume {_fmt(volume)} against the exact {_fmt(true_volume)} ({rel:+.3%})."
                if rel is not None else "volume not compared (an open mesh, or a body without an exact volume).")]
    values = {"two_sided_distance": distance.two_sided, "student_to_true": distance.student_to_true,
              "true_to_student": distance.true_to_student, "tolerance": spec.tolerance, "watertight": watertight,
              "convex": convex, "euler_characteristic": euler, "volume": volume if rel is not None else None,
              "true_volume": true_volume, "vertices": int(len(vertices)), "triangles": int(len(faces))}
    return TestResult(spec, passed, spec.points if passed else 0.0, "\n".join(lines), values)


def grade(rubric: Rubric, folder: Path, references: Path | None = None, keep_images: bool = False) -> GradeResult:
    """Every test of ``rubric`` on the files in ``folder``."""
    start = time.perf_counter()
    maker = None
    results = []
    for spec in rubric.tests:
        if spec.kind in ("image", "model"):
            maker = maker or ReferenceMaker(references)
            test = _image_test if spec.kind == "image" else _model_test
            results.append(test(spec, Path(folder), maker, keep_images))
        else:
            results.append(_mesh_test(spec, Path(folder)))
    return GradeResult(rubric, results, time.perf_counter() - start)
