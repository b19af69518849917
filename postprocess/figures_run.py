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


# --- the state of a chain at any instant, from its run directory ---------------------------
# (used by postprocess/figures.py and postprocess/movie.py)

def bridge_states(events, n):
    """(times, intact) from events.csv: intact[j] is the state of the n-1 bridges
    (0-based, bridge k+1) from times[j] on; cut and rupture break a bridge, reform
    re-forms it."""
    ev = events[events["kind"].isin(("cut", "rupture", "reform"))].sort_values("t_s",
                                                                              kind="stable")
    intact = np.ones(n - 1, dtype=bool)
    times, states = [-np.inf], [intact.copy()]
    for t, kind, bridge in zip(ev["t_s"], ev["kind"], ev["bridge"]):
        intact[int(bridge) - 1] = kind == "reform"
        times.append(float(t))
        states.append(intact.copy())
    return np.asarray(times), np.asarray(states)


def intact_at(bridges, t):
    """Intact bridges (bool, n-1) at time t, from bridge_states(...): events at t count."""
    times, states = bridges
    return states[np.searchsorted(times, t, side="right") - 1]


def front_events(events, eps=None):
    """Front rows of events.csv for one eps (default: the smallest), in time order,
    with x_per = (x_left + x_right) / 2 (SPEC.md section 7)."""
    fr = events[events["kind"] == "front"]
    if eps is None:
        eps = float(fr["eps"].min())
    fr = fr[np.isclose(fr["eps"].astype(float), eps, rtol=1e-6, atol=0.0)]
    fr = fr.assign(x_per=(fr["x_left_m"] + fr["x_right_m"]) / 2)
    return fr.sort_values(["t_s", "bridge"], kind="stable").reset_index(drop=True), eps


def front_at(fronts, t):
    """The latest front row at or before t (a pandas Series), or None before any."""
    k = np.searchsorted(fronts["t_s"].to_numpy(), t, side="right") - 1
    return None if k < 0 else fronts.iloc[k]


def snapshot_table(snapshots):
    """(times, x) from snapshots.csv.gz: x[j] holds the n positions at times[j]."""
    snaps = snapshots.sort_values(["step", "sphere"], kind="stable")
    steps = snaps["step"].to_numpy()
    cut = np.flatnonzero(np.diff(steps)) + 1
    n = cut[0] if len(cut) else len(snaps)
    x = snaps["x_m"].to_numpy().reshape(-1, n)
    times = snaps["t_s"].to_numpy()[::n]
    return times, x


def positions_at(table, t):
    """Positions (m) at time t: the snapshot at t, else linear interpolation between the
    two snapshots around t (clamped to the first/last one)."""
    times, x = table
    k = int(np.searchsorted(times, t, side="left"))
    if k < len(times) and np.isclose(times[k], t, rtol=1e-9, atol=0.0):
        return x[k].copy()
    if k == 0:
        return x[0].copy()
    if k >= len(times):
        return x[-1].copy()
    w = (t - times[k - 1]) / (times[k] - times[k - 1])
    return (1 - w) * x[k - 1] + w * x[k]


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
