"""Drawing a chain to scale with matplotlib: spheres by fragment, bridges, the final picture.

Engines never import it: entry points pass `final_picture` to outcome.finalize
when --picture asks for one, and postprocess draws its figures with it.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

plt.rcParams.update({"font.size": 11, "savefig.dpi": 150})


def draw_chain(ax, x, fragment, radius, y=0.0, fixed=True):
    """Spheres to scale at (x, y) in micrometres, coloured by fragment id."""
    um = 1e6
    cmap = plt.get_cmap("tab10")
    frag = np.asarray(fragment)
    circles = [Circle((xi * um, y), radius * um) for xi in x]
    colors = [cmap((f - 1) % 10) for f in frag]
    ax.add_collection(PatchCollection(circles, facecolors=colors, edgecolors="k", linewidths=0.4))
    if fixed:
        ax.plot([x[0] * um, x[-1] * um], [y, y], "kx", ms=5, label="fixed ends")


def chain_axes(ax, x_lim, y_lim):
    """An axis for spheres to scale: limits in µm, equal aspect, only the x axis drawn."""
    ax.set_xlim(*x_lim)
    ax.set_ylim(*y_lim)
    ax.set_aspect("equal")
    ax.set_yticks([])
    ax.grid(False)
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)


def plot_final(x, fragment, radius, path, title):
    """Final configuration (x in m) as a to-scale strip, one colour per fragment."""
    fig, ax = plt.subplots(figsize=(12, 1.9))
    draw_chain(ax, x, fragment, radius)
    um = 1e6
    ax.set_xlim(x[0] * um - 2 * radius * um, x[-1] * um + 2 * radius * um)
    ax.set_ylim(-2.5 * radius * um, 2.5 * radius * um)
    ax.set_aspect("equal")
    ax.set_yticks([])
    ax.set_xlabel("x (µm)")
    ax.set_title(title, fontsize=11)
    ax.legend(loc="upper right", fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def draw_bridges(ax, x, intact, radius, y=0.0, color="#4292c6"):
    """Intact liquid bridges with a gap (S > 0) as thin bars between the spheres (µm)."""
    from matplotlib.patches import Rectangle
    um = 1e6
    x = np.asarray(x)
    rects = []
    for k in np.flatnonzero(np.asarray(intact)):
        left, right = x[k] + radius, x[k + 1] - radius
        if right > left:
            rects.append(Rectangle((left * um, y - 0.25 * radius * um), (right - left) * um,
                                   0.5 * radius * um))
    coll = PatchCollection(rects, facecolors=color, edgecolors="none", zorder=0)
    ax.add_collection(coll)
    return coll


def final_picture(summary, x, fragment, path):
    """final.png of a run (outcome.finalize's `draw`): plot_final titled from its summary."""
    plot_final(x, fragment, summary["params"]["radius"], path,
               f"n = {summary['n']}, α = {summary['alpha']:.4g}: "
               f"{summary['n_fragments']} fragments, {summary['engine']} engine")
