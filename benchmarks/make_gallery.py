"""docs/gallery.md: one render of each lab variant (body preset) with its certificate line,
made by the same Renderer and certificate as `shadelab render` and `shadelab info`.

    PYTHONPATH=src python benchmarks/make_gallery.py
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from PIL import Image  # noqa: E402

from shadelab import Scene  # noqa: E402
from shadelab.geometry.bodies import KINDS, PRESETS  # noqa: E402
from shadelab.pipeline import Renderer  # noqa: E402


def main():
    out_dir = ROOT / "docs" / "gallery"
    out_dir.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    lines = ["# Gallery: every lab variant", "",
             "One render of each body preset (`--set body.preset=NAME`, 360 x 270, Cook-Torrance gold,",
             "per-pixel shading, tolerance 0.002) and its certificate from `shadelab info --json`",
             "(max_deviation: the proven bound on the two-sided distance; V, A: the polyhedron's volume",
             "and area; true V, true A: the body's). Made by `benchmarks/make_gallery.py`.", ""]
    for name in PRESETS:
        scene = Scene.default().updated({"body.preset": name, "render.width": 360, "render.height": 270})
        image = renderer.render(scene)
        path = out_dir / f"{name}.png"
        tmp = path.with_suffix(".tmp.png")
        Image.fromarray(image).save(tmp)
        tmp.replace(path)
        s = renderer.mesh.statistics()
        kind = scene["body.kind"]
        cert = (f"watertight {s['watertight']}, convex {s['convex']}, Euler {s['euler_characteristic']}, "
                f"{s['triangles']:,} triangles, max_deviation {s['max_deviation']:.3g}, "
                f"V {s['volume']:.6g} (true {s['true_volume']:.6g}), A {s['area']:.6g} (true {s['true_area']:.6g})")
        lines += [f"## {name}", "", f"`body.kind = \"{kind}\"`: {KINDS[kind]}.", "",
                  f"![{name}](gallery/{name}.png)", "", cert, ""]
        print(name, cert, flush=True)
    target = ROOT / "docs" / "gallery.md"
    tmp = target.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(target)


if __name__ == "__main__":
    main()
