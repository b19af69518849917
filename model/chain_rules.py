"""The rules of a chain run that every engine applies, each written once.

Plain arithmetic on scalars (numpy arrays work too where noted), so the fast
engine (fast_engine/kernel.py) and the YADE plugin's compiled step
(yade-scripts/bridge_step.py) compile these very functions with numba, and
the YADE monitors, the capillary engine and the LIGGGHTS converter call them
as they are: one definition, the same bits. SI units; SPEC.md sections 2, 6, 7.
"""
import math

# Events of a run (events.csv's `kind`), by code. Within one step they are written in
# this order: cut (step 0 only), ruptures, re-formed bridges, front arrivals (by eps,
# then bridge), contact starts and ends (by bridge); every engine writes them so.
EVENT_KINDS = ("cut", "rupture", "front", "contact_start", "contact_end", "reform")
CUT, RUPTURE, FRONT, CONTACT_START, CONTACT_END, REFORM = range(len(EVENT_KINDS))
# the place of each kind in a step's rows (contact starts and ends share theirs, by bridge)
EVENT_RANK = {"cut": 0, "rupture": 1, "reform": 2, "front": 3, "contact_start": 4,
              "contact_end": 4}

OVERLAP_LIMIT = 0.2  # a run stops with a numerical error once an overlap exceeds 0.2 R


def gap(x_left, x_right, two_r):
    """Surface gap S (m) of a bridge between spheres at x_left < x_right, radii summing
    to two_r (m): S = (x_right - x_left) - two_r; S <= 0 is contact (SPEC.md section 2)."""
    return x_right - x_left - two_r


def guard_violated(s, overlap_limit):
    """True if a gap s (m) is not finite or its overlap -s exceeds overlap_limit (m):
    the run stops (numerical guard). Branch-free (vectorizes when compiled); elementwise
    on numpy arrays."""
    return (abs(s) >= math.inf) | (s != s) | (-s > overlap_limit)


def crossing_fraction(s_prev, s, s_r):
    """Where in a step a gap going from s_prev to s crossed the rupture distance s_r,
    as a fraction of the step in [0, 1] (linear in the gap); 1 if it did not grow or
    the fraction is not a number (a non-finite gap)."""
    frac = (s_r - s_prev) / (s - s_prev) if s > s_prev else 1.0
    return min(max(frac, 0.0), 1.0) if frac == frac else 1.0


def rupture_time(k, dt, s_prev, s, s_r):
    """Time (s) of a rupture detected at step k of a run with fixed step dt (s): the first
    step with s > s_r, interpolated linearly in the gap within the step (SPEC.md
    section 7); a bridge beyond s_r at step 0 breaks at t = 0."""
    if k == 0:
        return 0.0
    return (k - 1 + crossing_fraction(s_prev, s, s_r)) * dt


def front_deviation(force, f0, two_sided):
    """How far a bridge's capillary force has left its initial value f0 (N): |F/F0 - 1|
    (two-sided, SPEC.md section 7) or the paper's literal |F/F0| - 1; the front has
    reached the bridge once this exceeds eps. Works on numpy arrays."""
    ratio = force / f0
    return abs(ratio - 1.0) if two_sided else abs(ratio) - 1.0


def guard_message(step, t, dt, overlap=None):
    """The error of a run stopped by a numerical guard (overlap in m, None: non-finite)."""
    what = ("non-finite positions" if overlap is None else
            f"overlap {overlap:.3g} m > {OVERLAP_LIMIT} R")
    return (f"step {step}, t = {t:.6g} s: {what}; beyond the small overlaps of Hertz's law: "
            f"the time step dt = {dt:.4g} s is too large for this impact or the spheres are "
            "too soft")
