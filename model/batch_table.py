"""yade-batch parameter tables, read as data (never eval()'d)."""
import re
from pathlib import Path

from errors import ParameterError


def read_table(path):
    """Rows of a yade-batch parameter table: {line number: {column: text}}.

    The format of YADE's utils.TableParamReader: '#' starts a comment, the
    first non-empty line holds column names (a trailing '!' is dropped),
    '=' repeats the value of the previous row, and a 'description' column is
    optional. Unlike YADE's readParamsFromTable, nothing is eval()'d.
    """
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ParameterError("table", f"cannot read {path}: {exc.strerror or exc}",
                             "a readable file") from None
    except UnicodeDecodeError as exc:
        raise ParameterError("table", f"{path} is not UTF-8 text (byte {exc.start})",
                             "a UTF-8 text table") from None
    rows, head, previous = {}, None, None
    for number, raw in enumerate(lines, start=1):
        cells = re.sub(r"#.*", "", raw).split()
        if not cells:
            continue
        if head is None:
            head = [c[:-1] if c.endswith("!") else c for c in cells]
            continue
        if len(cells) != len(head):
            raise ParameterError("table", f"{path}:{number} has {len(cells)} values for "
                                 f"{len(head)} columns", "one value per column")
        row = {}
        for col, cell in zip(head, cells):
            if cell == "=":
                if previous is None:
                    raise ParameterError("table", f"{path}:{number} uses '=' on the first row",
                                         "a value")
                cell = previous[col]
            row[col] = cell
        rows[number] = previous = row
    return rows


def table_row(spec):
    """The parameter mapping of a 'file:line' spec (as in $YADE_BATCH)."""
    path, _, line = spec.rpartition(":")
    try:
        number = int(line)
    except ValueError:
        raise ParameterError("YADE_BATCH", f"not 'table:line': {spec!r}", "file:line") from None
    rows = read_table(path)
    if number not in rows:
        raise ParameterError("YADE_BATCH", f"{path} has no parameter row on line {number}",
                             ", ".join(map(str, rows)) or "a table with rows")
    return {k: v for k, v in rows[number].items() if k != "description" and not k.startswith("!")}


