"""The capillary engine's events as a table, and bridge statistics over time (any scene).

    log = EventLog()
    bridges.on("*", log)          # CapillaryBridges: every formed / ruptured / contact event
    ...
    df = log.frame()              # pandas DataFrame, one row per event (EVENT_COLUMNS)
    history = bridge_history(df)  # intact bridges, formed, ruptured, contacts over time

An event is anything with the fields of capillary_bridges.BridgeEvent (kind,
step, time, id1, id2, pos1, pos2, gap, volume, reformed, preformed); plain
Python here, pandas only when a DataFrame is asked for.
"""
import csv
import math

EVENT_KINDS = ("formed", "ruptured", "contact_start", "contact_end")
EVENT_COLUMNS = ("kind", "step", "t_s", "id1", "id2", "gap_m", "volume_m3", "x1_m", "y1_m",
                 "z1_m", "x2_m", "y2_m", "z2_m", "reformed", "preformed")
HISTORY_COLUMNS = ("step", "t_s", "bridges", "formed", "preformed", "reformed", "ruptured",
                   "contacts")


def event_row(ev):
    """The EVENT_COLUMNS values of one event (volume NaN for a pair without a bridge)."""
    return (ev.kind, int(ev.step), float(ev.time), int(ev.id1), int(ev.id2), float(ev.gap),
            math.nan if ev.volume is None else float(ev.volume), *map(float, ev.pos1),
            *map(float, ev.pos2), bool(ev.reformed), bool(ev.preformed))


class EventLog:
    """A handler that keeps every event it is given (`bridges.on("*", log)`), in order.

    csv_path: also append each event to this CSV file (header EVENT_COLUMNS, floats as
    shortest round-trip text) as it happens; close() flushes it."""

    def __init__(self, csv_path=None):
        self.rows = []
        self._file = self._csv = None
        if csv_path is not None:
            self._file = open(csv_path, "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(EVENT_COLUMNS)

    def __call__(self, ev):
        row = event_row(ev)
        self.rows.append(row)
        if self._csv is not None:
            self._csv.writerow([repr(v) if isinstance(v, float) else v for v in row])

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = self._csv = None

    def frame(self):
        """The events as a pandas DataFrame (columns EVENT_COLUMNS)."""
        return events_frame(self.rows)


def events_frame(events):
    """A DataFrame (EVENT_COLUMNS) of events: BridgeEvent objects or event_row tuples."""
    import pandas as pd
    rows = [r if isinstance(r, tuple) else event_row(r) for r in events]
    df = pd.DataFrame(rows, columns=list(EVENT_COLUMNS))
    return df.astype({"step": "int64", "id1": "int64", "id2": "int64", "reformed": bool,
                      "preformed": bool})


def bridge_history(events, bridges=0, contacts=0):
    """Bridge statistics over time from the events alone: a DataFrame (HISTORY_COLUMNS),
    one row per step that had events (t_s: its latest event time; a rupture's time is
    interpolated inside its step), the counts after that step: intact `bridges`,
    cumulative `formed` (of which `preformed`, `reformed`) and `ruptured`, current
    `contacts` (sphere pairs with S <= 0; needs the contact events, i.e. a handler on
    "*" or "contact"). bridges, contacts: the counts before the first event (0 when the
    log starts with the run)."""
    import pandas as pd
    df = events if isinstance(events, pd.DataFrame) else events_frame(events)
    out = []
    counts = dict(bridges=bridges, formed=0, preformed=0, reformed=0, ruptured=0,
                  contacts=contacts)
    for step, g in (df.groupby("step", sort=True) if len(df) else ()):
        kinds = g["kind"]
        formed = int((kinds == "formed").sum())
        ruptured = int((kinds == "ruptured").sum())
        counts["bridges"] += formed - ruptured
        counts["formed"] += formed
        counts["preformed"] += int(g["preformed"][kinds == "formed"].sum())
        counts["reformed"] += int(g["reformed"][kinds == "formed"].sum())
        counts["ruptured"] += ruptured
        counts["contacts"] += int((kinds == "contact_start").sum()) - \
            int((kinds == "contact_end").sum())
        out.append({"step": int(step), "t_s": float(g["t_s"].max()), **counts})
    return pd.DataFrame(out, columns=list(HISTORY_COLUMNS))
