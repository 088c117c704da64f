"""matplotlib figures of the instruments. Only ``matplotlib.figure.Figure`` is used (no
pyplot, no global state), so the same drawing serves the command line (Agg) and the
viewer's Qt canvas."""
from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn: --json needs none
    from matplotlib.figure import Figure

from ..errors import SceneError, quote
from .albedo import OVER_ONE_MARGIN

__all__ = ["draw_lobe", "draw_albedo", "lobe_figure", "albedo_figure", "comparison_figure", "figure_bytes",
           "material_summary", "as_written", "FIGURE_FORMATS", "DIFFERENCE_CMAP"]

FIGURE_FORMATS = (".png", ".svg", ".pdf")
DIFFERENCE_CMAP = "magma"  # perceptually uniform, dark = no difference (FLIP's own map too)
_STYLES = {"lambert": ("#7f7f7f", ":"), "phong": ("#1f77b4", "-"), "blinn_phong": ("#2ca02c", "-"),
           "cook_torrance": ("#d62728", "-"), "cook_torrance/physical": ("#9467bd", "--"),
           "blinn_phong/b=4a": ("#2ca02c", "--")}
# Curves above this are drawn off the top, with their peak written in the legend.
_ALBEDO_TOP = 2.5


def as_written(text: str) -> str:
    """``text`` that matplotlib shows as written, for text that is partly shadelab's own
    mathtext: every '$' escaped, so a user's file name, key or value ('cone$$.toml',
    'a_$\\x$') is never parsed as math. Text that is wholly the user's is drawn with
    parse_math=False instead."""
    return str(text).replace("$", r"\$")


def _style(label: str) -> dict:
    colour, dash = _STYLES.get(label, ("#000000", "-"))
    return {"color": colour, "linestyle": dash, "linewidth": 1.6}


def material_summary(material) -> str:
    if material.model == "user":  # a model file: its name and parameters
        values = ", ".join(f"{k} {v:g}" for k, v in material.user_values().items())
        from pathlib import Path

        return f"model file {Path(material.user_model).name}" + (f": {values}" if values else "")
    return (f"shininess a {material.shininess:g}, blinn_shininess b {material.blinn_shininess:g}, "
            f"roughness {material.roughness:g}, f0 {material.f0:g}; "
            f"D {material.distribution}, G {material.geometry}, F {material.fresnel}")


def draw_lobe(polar_ax, cart_ax, theta_l: float, theta_v, curves: dict) -> None:
    """S against the signed view angle: polar (radius S, the normal up) and, unless
    ``cart_ax`` is None, Cartesian."""
    from matplotlib.ticker import MaxNLocator

    theta_v = np.asarray(theta_v, dtype=np.float64)
    polar_ax.set_theta_zero_location("N")
    polar_ax.set_theta_direction(-1)  # positive theta_v to the right, the light on the left
    polar_ax.set_thetamin(-90)
    polar_ax.set_thetamax(90)
    peak = max([max(s) for s in curves.values()] + [0.0])
    r_max = peak * 1.08 if peak > 0 else 1.0
    for label, s in curves.items():
        polar_ax.plot(np.radians(theta_v), s, label=label, **_style(label))
        if cart_ax is not None:
            cart_ax.plot(theta_v, s, label=label, **_style(label))
    polar_ax.set_rlim(0.0, r_max)
    # At most four radius labels: along the half-disc's base, matplotlib's default seven or
    # eight ran into one another ("16141210 8 6 4 2 0") in the viewer's Plots dock.
    polar_ax.yaxis.set_major_locator(MaxNLocator(nbins=3))
    for angle, text, style in ((-theta_l, "L", "-"), (theta_l, "mirror", ":")):
        polar_ax.plot([math.radians(angle)] * 2, [0.0, r_max], color="#ff9900", linestyle=style, linewidth=1.0)
        polar_ax.annotate(text, (math.radians(angle), r_max), ha="center", va="bottom", color="#cc7a00",
                          fontsize=8, annotation_clip=False)
    polar_ax.set_title(r"polar: radius S, view angle $\theta_V$", fontsize=9)
    if cart_ax is None:
        return
    cart_ax.axvline(theta_l, color="#ff9900", linestyle=":", linewidth=1.0)
    cart_ax.axvline(-theta_l, color="#ff9900", linestyle="-", linewidth=1.0)
    cart_ax.set_xlim(-90, 90)
    cart_ax.set_xticks(range(-90, 91, 30))
    cart_ax.set_xlabel(r"signed view angle $\theta_V$ (deg; mirror direction at $+\theta_L$)")
    cart_ax.set_ylabel("S")
    cart_ax.grid(True, alpha=0.3)
    cart_ax.legend(fontsize=8, loc="upper left")


def draw_albedo(ax, theta_v, curves: dict, flag_over_one: bool = False) -> None:
    """A(theta_v), with the white-furnace limit A = 1; ``flag_over_one``: a curve above 1
    (by more than the quadrature's error) says "returns more than it receives" in the
    legend (``shadelab plot albedo``; the report's translated legend does not say it yet)."""
    theta_v = np.asarray(theta_v, dtype=np.float64)
    top = 1.1
    for label, a in curves.items():
        a = np.asarray(a)
        shown = label
        if a.max() > _ALBEDO_TOP:
            i = int(a.argmax())
            shown = f"{label} (off the top: {a[i]:.3g} at {theta_v[i]:g} deg)"
        if flag_over_one and a.max() > 1.0 + OVER_ONE_MARGIN:  # the white furnace fails: say it
            i = int(a.argmax())
            shown += f" — returns more than it receives: A = {a[i]:.4g} at {theta_v[i]:g} deg"
        top = max(top, min(a.max(), _ALBEDO_TOP) * 1.05)
        ax.plot(theta_v, a, label=shown, **_style(label))
    ax.axhline(1.0, color="black", linewidth=0.8, linestyle="-.", label="A = 1: returns all it receives")
    ax.set_xlim(0, 90)
    ax.set_ylim(0, top)
    ax.set_xticks(range(0, 91, 15))
    ax.set_xlabel(r"view angle $\theta_V$ (deg from the normal)")
    ax.set_ylabel(r"albedo $A(\theta_V) = \frac{1}{\pi}\int_\Omega S\,d\omega_L$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")


def lobe_figure(theta_l: float, theta_v, curves: dict, material, title: str = "") -> Figure:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.8), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=(1.15, 1))
    polar = fig.add_subplot(grid[0], projection="polar")
    cart = fig.add_subplot(grid[1])
    draw_lobe(polar, cart, theta_l, theta_v, curves)
    fig.suptitle(f"{as_written(title)}specular factor S in the plane of incidence, light at "
                 rf"$\theta_L$ = {theta_l:g}°" + "\n" + material_summary(material), fontsize=10)
    return fig


def albedo_figure(theta_v, curves: dict, material, method: str, title: str = "") -> Figure:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    draw_albedo(ax, theta_v, curves, flag_over_one=True)
    fig.suptitle(f"{title}directional albedo of the specular term (white furnace)\n{material_summary(material)}",
                 fontsize=10, parse_math=False)
    ax.set_title("integration: " + method, fontsize=7, color="#555555")
    return fig


def comparison_figure(a: np.ndarray, b: np.ndarray, comparison, map_kind: str, titles=("A", "B")) -> Figure:
    """A | B | the difference in false colour with its colour bar, the measures beneath."""
    from matplotlib.figure import Figure

    h, w, _ = a.shape
    dpi = 100
    fig = Figure(figsize=(max(3 * w + 120, 900) / dpi, (h + 150) / dpi), dpi=dpi, layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, image, title in zip(axes, (a, b), titles):
        ax.imshow(image, interpolation="nearest")
        ax.set_title(title, fontsize=9, parse_math=False)  # file names and --set values, as typed
    if map_kind == "flip":
        shown, vmax, what = comparison.flip_map, 1.0, "ꟻLIP error (0 = none, 1 = largest)"
    else:
        shown = comparison.difference
        vmax = max(1, int(shown.max()))
        what = "|A − B| in levels (max over R, G, B)"
    image = axes[2].imshow(shown, cmap=DIFFERENCE_CMAP, vmin=0, vmax=vmax, interpolation="nearest")
    axes[2].set_title("difference: " + ("ꟻLIP" if map_kind == "flip" else "levels"), fontsize=9)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(image, ax=axes[2], fraction=0.046, pad=0.02).set_label(what, fontsize=8)
    fig.suptitle(metrics_line(comparison.metrics), fontsize=9, parse_math=False)
    return fig


def metrics_line(m: dict) -> str:
    psnr = "identical (no finite PSNR)" if m["psnr"] is None else f"PSNR {m['psnr']:.2f} dB"
    flip = "" if m.get("flip_mean") is None else f" · mean ꟻLIP {m['flip_mean']:.4f}"
    return (f"{psnr} · max diff {m['max_diff']} · mean diff {m['mean_diff']:.3f} levels · "
            f"ΔE00 mean {m['delta_e_mean']:.3f}, max {m['delta_e_max']:.3f}{flip} · "
            f"{m['pixels_differing']:,} pixels differ")


def figure_bytes(fig: Figure, path: str) -> bytes:
    """The figure encoded in the format its path's extension names."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise SceneError(f"output {quote(str(path))}: unknown extension {quote(suffix)}; allowed are "
                         + ", ".join(FIGURE_FORMATS))
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix[1:], dpi=fig.dpi if suffix == ".png" else None, metadata=_metadata(suffix))
    return buf.getvalue()


def _metadata(suffix: str) -> dict:
    # No creation dates: the same input gives the same file.
    return {".svg": {"Date": None}, ".pdf": {"CreationDate": None}}.get(suffix, {})
