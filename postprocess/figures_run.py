"""Pictures of one run: the final configuration of the chain."""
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
