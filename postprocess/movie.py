"""The supplementary movie: the motion of one chain, as an animated GIF (and MP4).

Used by paper_figures.py (figure 'movie'); it needs a run with dense
snapshots (paper_figures.py reruns the chain for that). Spheres are drawn to scale
and coloured by the fragment they end in; intact bridges are blue bars, the
front (x_per of the latest front event, SPEC.md section 7) a red arrow, and
the time is stamped in µs.
"""
import os
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402

from model import picture  # noqa: E402
from . import run_history  # noqa: E402
from model import rundir  # noqa: E402

UM, US = 1e6, 1e6
DPI = 100   # 1200 x 220 pixels (even, as H.264 wants)
FFMPEG = "/usr/bin/ffmpeg"


def ffmpeg_available():
    """True if matplotlib can write MP4 (ffmpeg on PATH or at /usr/bin/ffmpeg)."""
    if not shutil.which(plt.rcParams["animation.ffmpeg_path"]) and os.path.exists(FFMPEG):
        plt.rcParams["animation.ffmpeg_path"] = FFMPEG
    return animation.FFMpegWriter.isAvailable()


def frame_indices(times, frames):
    """Indices of about `frames` snapshots evenly spread in time, first and last included."""
    times = np.asarray(times)
    if frames >= len(times):
        return np.arange(len(times))
    want = np.linspace(times[0], times[-1], max(2, frames))
    idx = np.unique(np.clip(np.searchsorted(times, want), 0, len(times) - 1))
    return idx


def make_movie(chain, out, stem, frames=200, fps=20, mp4=True, hold_s=1.5):
    """Write out/stem.gif (and out/stem.mp4 if ffmpeg exists); returns the paths.

    chain: a paper_figures.Chain (summary, bridges, fronts, snapshots, final state).
    The last frame is held for hold_s seconds.
    """
    times, xs = chain.snaps
    idx = frame_indices(times, frames)
    idx = np.concatenate([idx, np.full(int(round(hold_s * fps)), idx[-1])])
    R = chain.radius
    colour_by = chain.final["fragment"].to_numpy()
    n_frag = int(colour_by.max())
    fig, ax = plt.subplots(figsize=(12, 2.2), dpi=DPI)
    picture.chain_axes(ax, (xs[0].min() * UM - 2.5 * R * UM, xs[0].max() * UM + 2.5 * R * UM),
                       (-2.0 * R * UM, 4.2 * R * UM))
    ax.set_xlabel("x (µm)")
    ax.plot([xs[0][0] * UM, xs[0][-1] * UM], [0, 0], "kx", ms=6, zorder=5)
    ax.set_title(f"n = {chain.n}, α = {chain.alpha:.4g}: colour = the fragment each sphere ends "
                 f"in ({n_frag} fragments)\nblue = intact bridges, red arrow = front "
                 f"(ε = {chain.eps:g}), × = fixed ends", fontsize=11)
    stamp = ax.text(0.0, 0.97, "", transform=ax.transAxes, ha="left", va="top", fontsize=12,
                    family="monospace")
    arrow = ax.annotate("", xy=(0, 1.15 * R * UM), xytext=(0, 3.6 * R * UM),
                        arrowprops=dict(color="red", width=2.2, headwidth=8, headlength=7))
    dynamic = []
    fig.tight_layout()

    def draw(k):
        while dynamic:
            dynamic.pop().remove()
        t = times[k]
        x = xs[k]
        intact = run_history.intact_at(chain.bridges, t)
        before = len(ax.collections)
        picture.draw_bridges(ax, x, intact, R)
        picture.draw_chain(ax, x, colour_by, R, fixed=False)
        dynamic.extend(ax.collections[before:])
        fr = run_history.front_at(chain.fronts, t)
        if fr is None:
            arrow.set_visible(False)
            where = "—"
        else:
            xp = float(fr["x_per"]) * UM
            arrow.set_visible(True)
            arrow.xy = (xp, 1.15 * R * UM)
            arrow.set_position((xp, 3.6 * R * UM))
            where = f"bridge {int(fr['bridge']):3d}"
        stamp.set_text(f"t = {t * US:6.3f} µs   front: {where}   "
                       f"broken: {int(np.count_nonzero(~intact)):3d}")
        return []

    anim = animation.FuncAnimation(fig, draw, frames=idx, blit=False, repeat=False)
    paths = [rundir.atomic_write(Path(out) / f"{stem}.gif",
                          lambda tmp: anim.save(tmp, writer=animation.PillowWriter(fps=fps),
                                                dpi=DPI))]
    if mp4:
        if ffmpeg_available():
            paths.append(rundir.atomic_write(
                Path(out) / f"{stem}.mp4",
                lambda tmp: anim.save(tmp, writer=animation.FFMpegWriter(
                    fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"]), dpi=DPI)))
        else:
            print(f"movie: ffmpeg not found: {stem}.mp4 not written (the GIF is)", flush=True)
    plt.close(fig)
    return paths
