"""The instruments' figures in the report's language: drawn by analysis/plots.py's own
``draw_lobe`` / ``draw_albedo`` / ``comparison_figure`` (the same curves and styles as
``shadelab plot`` and ``compare``), then their words replaced from the strings table."""
from __future__ import annotations

from matplotlib.figure import Figure

from .strings import strings

__all__ = ["lobe_figure", "albedo_figure", "comparison_figure"]


def _relabel_legend(ax, t) -> None:
    legend = ax.get_legend()
    if legend is None:
        return
    for text in legend.get_texts():
        label = text.get_text()
        head, _, tail = label.partition(" (")
        if head in t.curve_labels:
            shown = t.curve_labels[head]
            if tail:  # "(off the top: 9.8 at 89.5 deg)": its numbers kept
                shown += " (" + t.translate_off_top(tail.rstrip(")")) + ")"
            text.set_text(shown)
        elif label.startswith("A = 1"):
            text.set_text(t["albedo_limit"])


def lobe_figure(theta_l, theta_v, curves, material, lang: str) -> Figure:
    from ..analysis.plots import draw_lobe

    t = strings(lang)
    fig = Figure(figsize=(10, 4.2), layout="constrained", dpi=110)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.15, 1))
    polar = fig.add_subplot(grid[0], projection="polar")
    cart = fig.add_subplot(grid[1])
    draw_lobe(polar, cart, theta_l, theta_v, curves)
    polar.set_title(t["lobe_polar_title"], fontsize=9)
    for text in polar.texts:
        if text.get_text() == "mirror":
            text.set_text(t["mirror"])
    cart.set_xlabel(t["lobe_xlabel"])
    _relabel_legend(cart, t)
    fig.suptitle(t["lobe_suptitle"].format(theta_l=t.num(theta_l)), fontsize=10)
    return fig


def albedo_figure(theta_v, curves, material, lang: str) -> Figure:
    from ..analysis.plots import draw_albedo

    t = strings(lang)
    fig = Figure(figsize=(8, 4.6), layout="constrained", dpi=110)
    ax = fig.add_subplot(1, 1, 1)
    draw_albedo(ax, theta_v, curves)
    ax.set_xlabel(t["albedo_xlabel"])
    ax.set_ylabel(t["albedo_ylabel"])
    _relabel_legend(ax, t)
    fig.suptitle(t["albedo_suptitle"], fontsize=10)
    return fig


def comparison_figure(image_a, image_b, comparison, lang: str, labels: tuple[str, str] | None = None) -> Figure:
    from ..analysis.plots import comparison_figure as draw

    t = strings(lang)
    fig = draw(image_a, image_b, comparison, "levels", labels or (t["compare_a"], t["compare_b"]))
    axes = fig.axes
    axes[2].set_title(t["compare_diff_title"], fontsize=9)
    for ax in axes[3:]:  # the colour bar
        ax.set_ylabel(t["compare_bar"], fontsize=8)
    fig.suptitle("")
    return fig
