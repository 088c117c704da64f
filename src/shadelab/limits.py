"""The size limits the scene's schema and the public body class share (geometry does not
import the scene, so they live here): every length a scene gives lies within
[LENGTH_MIN, LENGTH_MAX], and a body is neither a needle, a sheet nor a sliver."""
from __future__ import annotations

__all__ = ["LENGTH_MIN", "LENGTH_MAX", "MAX_PROPORTION", "MIN_THICKNESS", "fmt", "proportion_excess"]

# Every length a scene gives (body sizes, scale, distance, positions) lies within these:
# world sizes then stay within 1e-60..1e60, so every product a frame needs (areas,
# volumes, squared distances, depth-range terms: at most fourth powers) is a normal double.
LENGTH_MIN, LENGTH_MAX = 1e-30, 1e30
# A body whose largest size is more than this times its smallest is a needle or a sheet:
# at 1e6 : 1 its thin side is 1/60 pixel when its long side fills a 16384-pixel frame,
# and near 1e12 : 1 the convexity check of its double-precision vertices fails.
MAX_PROPORTION = 1e6
# The same bound for what a cut leaves: along its shortest generatrix the kept body must be
# at least this fraction of the generatrix (a cut just above the base, [0, 0, -1, 1e-300],
# leaves a sliver of volume 0 whose caps coincide).
MIN_THICKNESS = 1.0 / MAX_PROPORTION


def fmt(x: float) -> str:
    """A limit or a value in a message: integers plainly, others as repr without 'e+'."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x)).replace("e+", "e")


def proportion_excess(a: float, b: float, height: float) -> str | None:
    """Why the sizes make a needle or a sheet, or None."""
    sizes = (a, b, height)
    if max(sizes) <= MAX_PROPORTION * min(sizes):
        return None
    return (f"body.a, body.b, body.height = {', '.join(fmt(x) for x in sizes)}: the largest may be at most "
            f"{fmt(MAX_PROPORTION)} times the smallest (a thinner needle or sheet cannot be shown)")
