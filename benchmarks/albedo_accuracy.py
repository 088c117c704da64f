"""How accurate is ``shadelab.analysis.albedo``? Compares it with scipy's adaptive
quadrature (tests/brdf_reference.py: other coordinates, an independent S, tolerance 1e-9)
over 41 materials x 7 view angles, grazing ones included, and prints the worst error.

    PYTHONPATH=src:tests .venv/bin/python benchmarks/albedo_accuracy.py    (a few minutes)
"""
import itertools
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from brdf_reference import albedo_reference  # noqa: E402

from shadelab import Scene  # noqa: E402
from shadelab.analysis.albedo import albedo, lobe_width  # noqa: E402

ANGLES = [0, 20, 45, 70, 85, 89, 89.5]


def cases():
    for n in (1.0, 5.0, 100.0, 10000.0):
        yield {"model": "phong", "shininess": n}
    for n in (1.0, 32.0, 10000.0):
        yield {"model": "blinn_phong", "shininess": n}
    for d, g, norm, m in itertools.product(["beckmann", "ggx"], ["v_cavity", "smith"], ["text", "physical"],
                                           [0.01, 0.25, 1.0]):
        yield {"distribution": d, "geometry": g, "normalization": norm, "roughness": m}
    for f in ("schlick_vh", "simple"):
        yield {"fresnel": f, "roughness": 0.1}
    yield {"geometry": "smith", "roughness": 0.05}
    yield {"roughness": 0.1}


def main():
    warnings.simplefilter("ignore")  # quad's round-off notices at 1e-9
    worst, count = (0.0, None), 0
    for changes in cases():
        mat = Scene.default().updated({f"material.{k}": v for k, v in changes.items()}).material()
        ours = albedo(mat, ANGLES)
        ref = np.array([albedo_reference(mat, t, 2 * lobe_width(mat)) for t in ANGLES])
        err = np.abs(ours - ref)
        count += len(ANGLES)
        i = int(err.argmax())
        print(f"{changes}: max error {err[i]:.2e} at {ANGLES[i]} deg (A = {ref[i]:.4g})", flush=True)
        if err[i] > worst[0]:
            worst = (err[i], (changes, ANGLES[i]))
    print(f"worst of {count} points: {worst[0]:.2e} at {worst[1]}")


if __name__ == "__main__":
    main()
