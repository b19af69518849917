"""The state of a chain at any instant, reconstructed from its run directory
(bridge states, front, positions), for figures and the movie."""
import numpy as np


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
    """(times, x) from the snapshots (rundir.read_snapshots): x[j] holds the n positions
    at times[j]."""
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
