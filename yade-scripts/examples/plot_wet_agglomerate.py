"""Draw the wet-agglomerate example from its output folder (plain Python, no YADE).

    /usr/bin/python3 yade-scripts/examples/plot_wet_agglomerate.py RUN_DIR [--out PNG]

Three snapshots of snapshots.npz in 3D (spheres coloured by liquid-bonded
fragment: the largest fragments in colours, single spheres grey) and the
bridge statistics of bridges.csv against time. Default output: RUN_DIR/picture.png
(docs/bridges-example.png was made with --out docs/bridges-example.png).
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # bootstrap: layout.py
import layout  # noqa: E402

import numpy as np  # noqa: E402


def colours(fragment, n_colours=8):
    """An RGBA per sphere: the n largest fragments (of >= 2 spheres) in colours, others grey."""
    import matplotlib
    sizes = np.bincount(fragment)
    order = [f for f in np.argsort(-sizes, kind="stable") if sizes[f] >= 2][:n_colours]
    palette = matplotlib.colormaps["tab10"]
    out = np.tile(np.array([0.6, 0.6, 0.6, 0.5]), (fragment.size, 1))
    for c, f in enumerate(order):
        out[fragment == f] = palette(c)
    return out


def summary_speed(run):
    import json
    try:
        return f"{json.loads((run / 'summary.json').read_text())['params']['speed']:g} m/s"
    except (OSError, ValueError, KeyError):
        return "its speed"


def draw(run, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    snap = np.load(run / "snapshots.npz")
    stats = pd.read_csv(run / "bridges.csv")
    pos, frag, radius = snap["pos"], snap["fragment"], snap["radius"]
    n_frag = [np.unique(f).size for f in frag]
    frames = sorted({0, int(round(0.3 * (len(pos) - 1))), len(pos) - 1})
    fig = plt.figure(figsize=(13, 8.6))
    allp = pos.reshape(-1, 3) * 1e3
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    lo[2] = 0.0
    extent = np.maximum(hi - lo, 1e-9)
    for j, f in enumerate(frames):
        ax = fig.add_subplot(2, len(frames), j + 1, projection="3d")
        p = pos[f] * 1e3
        # marker area ~ the sphere's size on an axis ~ 300 points wide
        size = (2 * radius * 1e3 / extent[:2].max() * 300 * 0.55) ** 2
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=size, c=colours(frag[f]), depthshade=True,
                   edgecolors="none")
        gx, gy = np.meshgrid([lo[0], hi[0]], [lo[1], hi[1]])
        ax.plot_surface(gx, gy, np.zeros_like(gx), color="tan", alpha=0.3)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(0, hi[2])
        ax.set_box_aspect(tuple(extent))
        ax.view_init(elev=32, azim=-60)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.set_title(f"t = {snap['t'][f] * 1e3:.2f} ms: {n_frag[f]} fragment"
                     f"{'s' if n_frag[f] > 1 else ''}", fontsize=10)
    t = stats["t_s"] * 1e3
    ax = fig.add_subplot(2, 2, 3)
    ax.plot(t, stats["bridges"], label="intact bridges")
    ax.plot(t, stats["ruptured"], label="ruptured (cumulative)")
    ax.plot(t, stats["formed"] - stats["formed"].iloc[0], label="formed at contact (cumulative)")
    ax.plot(t, stats["contacts"], label="contacts between spheres")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("number")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 2, 4)
    ax.plot(t, stats["fragments"], label="fragments (liquid-bonded clusters)")
    ax.plot(t, stats["largest_fragment"], label="spheres in the largest")
    ax.set_yscale("log")
    ax2 = ax.twinx()
    ax2.plot(t, stats["z_centre_m"] * 1e3, color="k", ls=":", label="mean height (mm)")
    ax2.set_ylabel("mean height of the spheres (mm)")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("count")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="center right")
    ax.grid(alpha=0.3)
    n = pos.shape[1]
    fig.suptitle(f"Wet agglomerate of {n} spheres dropped on a plane at {summary_speed(run)}: "
                 "YADE Hertz-Mindlin + CapillaryBridges (Bagheri force, Willett rupture)\n"
                 "colours: the largest liquid-bonded fragments; grey: smaller ones and single "
                 "spheres", fontsize=11)
    fig.subplots_adjust(left=0.06, right=0.94, top=0.88, bottom=0.07, wspace=0.25, hspace=0.15)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    return png


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="the example's --out folder")
    ap.add_argument("--out", default=None, help="PNG to write (default: RUN_DIR/picture.png)")
    args = ap.parse_args(argv)
    print(draw(Path(args.run), Path(args.out or Path(args.run) / "picture.png")))


if __name__ == "__main__":
    main()
