"""CSV export of coordinate and marker tables (written atomically).

CoordinateTable → ``time,<label>...``; MarkerTable → ``time,<name>_x,<name>_y,
<name>_z...`` in metres.  Numbers are written at full double precision; a
missing value (NaN) is an empty field.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from ..io import atomic_write_text
from .table import CoordinateTable, MarkerTable


def _fmt(x: float) -> str:
    return "" if math.isnan(x) else repr(float(x))


def _quote(label: str) -> str:
    return '"' + label.replace('"', '""') + '"' if any(c in label for c in ',"\n') else label


def format_csv(table: CoordinateTable | MarkerTable) -> str:
    if isinstance(table, MarkerTable):
        header = ["time"] + [f"{n}_{c}" for n in table.names for c in "xyz"]
        values = table.positions.reshape(table.n_frames, -1)
    elif isinstance(table, CoordinateTable):
        header = ["time", *table.labels]
        values = table.data
    else:
        raise TypeError(f"cannot write {type(table).__name__} as CSV")
    lines = [",".join(_quote(h) for h in header)]
    lines += [",".join([_fmt(t)] + [_fmt(v) for v in row])
              for t, row in zip(table.time.tolist(), values.tolist())]
    return "\n".join(lines) + "\n"


def write_csv(path: str | os.PathLike, table: CoordinateTable | MarkerTable) -> Path:
    """Write ``table`` as CSV; angles stay in the table's unit (see
    ``CoordinateTable.in_degrees``)."""
    return atomic_write_text(path, format_csv(table))
