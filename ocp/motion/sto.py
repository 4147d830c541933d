"""OpenSim .mot/.sto storage files: reader and writer.

Both header styles are read: the old one (a name line, ``version=1``,
``nRows``, ``nColumns``, ``inDegrees``, free comment lines, ``endheader``) and
the TimeSeriesTable one (``DataType=``, ``version=3``, ``OpenSimVersion=``).
The data are trusted over the header: a wrong ``nRows``/``nColumns`` (Moco's
``coordinates.sto`` says 40 columns and has 32) becomes a warning.

Column labels that are state paths are shortened: ``/jointset/hip_r/
hip_flexion_r/value`` → ``hip_flexion_r``.  ``.../speed`` columns are moved
to a separate table, :attr:`CoordinateTable.speeds` (same labels, same time),
so the main table holds coordinate values only; other state paths
(``/forceset/soleus_r/activation`` ...) keep their full label.

Unit sanity, for files of coordinate values (header name "Coordinates..."
without "speed"/"acceleration", or ``/value`` state-path labels) declared in
radians: a column that exceeds one full turn (2π) -- translational-looking
columns ``*_tx/_ty/_tz`` excepted -- or that equals another column times 180/π
is flagged in ``suspicious_columns`` and ``warnings`` (Moco's
``knee_angle_*_beta`` are stored in degrees although the header says
radians).  The reader never rescales such columns itself.
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import MotionError
from ..io import atomic_write_text
from .tables.common import check_increasing
from .tables.coordinates import CoordinateTable

_STATE_VALUE = re.compile(r"^/jointset/[^/]+/([^/]+)/value$")
_STATE_SPEED = re.compile(r"^/jointset/[^/]+/([^/]+)/speed$")
_TRANSLATIONAL = re.compile(r"(_t[xyz]|translation)$")
_NAN_WORDS = {"nan", "-nan", "+nan", "-nan(ind)", "nan(ind)", "1.#qnan", "-1.#qnan", "1.#ind",
              "-1.#ind", "na", "n/a"}


def _parse_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        if text.lower() in _NAN_WORDS:
            return math.nan
        raise


def _split_fields(line: str) -> list[str]:
    if "\t" in line:
        fields = [f.strip() for f in line.split("\t")]
        while fields and fields[-1] == "":
            fields.pop()
        return fields
    return line.split()


def _read_lines(path: Path) -> list[str]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise MotionError("file not found", source=path) from None
    except IsADirectoryError:
        raise MotionError("is a directory, expected a .mot/.sto file", source=path) from None
    return text.splitlines()


def _parse_header(lines: list[str], path: Path) -> tuple[int, str, dict[str, str], list[str]]:
    """Index of the labels line, name, key=value entries and comment lines."""
    name, meta, comments = "", {}, []
    for i, raw in enumerate(lines):
        line = raw.strip()
        if line.lower() == "endheader":
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j == len(lines):
                raise MotionError("no column labels after 'endheader'", source=path,
                                  where=f"line {i + 1}")
            return j, name, meta, comments
        if not line:
            continue
        if "=" in line and not line.startswith("#"):
            key, _, value = line.partition("=")
            meta[key.strip()] = value.strip()
        elif i == 0:
            name = line
        else:
            comments.append(line.lstrip("#").strip())
    raise MotionError("no 'endheader' line; expected an OpenSim .mot/.sto header ending in "
                      "'endheader'", source=path)


def _header_int(meta: dict[str, str], key: str, path: Path, notes: list[str]) -> int | None:
    value = meta.get(key)
    if value is None:
        return None
    try:
        return int(float(value))
    except ValueError:
        notes.append(f"header {key}={value!r} is not a number; ignored")
        return None


def _holds_coordinates(name: str, file_labels: Sequence[str]) -> bool:
    lowered = name.lower()
    if "coordinate" in lowered and not any(w in lowered for w in ("speed", "accel", "qdot")):
        return True
    return any(_STATE_VALUE.match(lab) for lab in file_labels)


def _flag_units(labels: Sequence[str], data: np.ndarray, in_degrees: bool
                ) -> tuple[list[str], list[str]]:
    """Columns whose values contradict a radians declaration."""
    if in_degrees or data.size == 0:
        return [], []
    suspicious, notes = [], []
    with np.errstate(invalid="ignore"):
        peak = np.nanmax(np.abs(data), axis=0) if data.shape[0] else np.zeros(len(labels))
    peak = np.nan_to_num(peak)
    angular = [i for i, lab in enumerate(labels) if not _TRANSLATIONAL.search(lab)
               and not lab.startswith("/")]
    for i in angular:
        if peak[i] > 2 * math.pi:
            suspicious.append(labels[i])
            notes.append(f"column {labels[i]}: max |value| = {peak[i]:.4g} exceeds 2*pi although "
                         "the header says radians; it is probably in degrees (not converted; "
                         "recompute it, e.g. from its coupler constraint)")
    scale = 180.0 / math.pi
    for i in angular:
        for j in angular:
            if i == j or peak[j] == 0 or not (peak[i] > 1.0):
                continue
            ratio_ok = abs(peak[i] - scale * peak[j]) <= 1e-3 * peak[i]
            if ratio_ok and np.nanmax(np.abs(data[:, i] - scale * data[:, j])) <= 1e-4 * peak[i]:
                if labels[i] not in suspicious:
                    suspicious.append(labels[i])
                notes.append(f"column {labels[i]} equals column {labels[j]} x 180/pi: it is "
                             f"stored in degrees while the header says radians")
                break
    return suspicious, notes


def read_sto(path: str | os.PathLike) -> CoordinateTable:
    """Read an OpenSim .mot or .sto file (see the module doc for the rules)."""
    path = Path(path)
    lines = _read_lines(path)
    label_line, name, meta, comments = _parse_header(lines, path)
    notes: list[str] = []

    file_labels = _split_fields(lines[label_line])
    if not file_labels or file_labels[0].lower() != "time":
        raise MotionError(f"first column label is {file_labels[0] if file_labels else '(none)'!r}; "
                          "expected 'time'", source=path, where=f"line {label_line + 1}")
    if len(set(file_labels)) != len(file_labels):
        dup = sorted({lab for lab in file_labels if file_labels.count(lab) > 1})
        raise MotionError(f"duplicate column labels {', '.join(dup)}", source=path,
                          where=f"line {label_line + 1}")
    width = len(file_labels)

    rows: list[list[float]] = []
    row_lines: list[int] = []
    for k in range(label_line + 1, len(lines)):
        line = lines[k]
        if not line.strip():
            continue
        fields = _split_fields(line)
        if len(fields) != width:
            raise MotionError(f"row has {len(fields)} fields, expected {width} (one per column "
                              "label, time included)", source=path, where=f"line {k + 1}")
        try:
            rows.append([_parse_float(f) for f in fields])
            row_lines.append(k + 1)
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise MotionError(f"{bad!r} is not a number", source=path,
                              where=f"line {k + 1}") from None
    if not rows:
        raise MotionError("no data rows after the column labels", source=path)
    array = np.array(rows, float)
    time, values = array[:, 0], array[:, 1:]
    if not np.all(np.isfinite(time)):
        k = int(np.flatnonzero(~np.isfinite(time))[0])
        raise MotionError(f"time of data row {k + 1} is not a finite number", source=path,
                          where=f"line {row_lines[k]}")
    check_increasing(time, path, row_lines)

    n_rows = _header_int(meta, "nRows", path, notes)
    n_cols = _header_int(meta, "nColumns", path, notes)
    if n_rows is not None and n_rows != len(rows):
        notes.append(f"header says nRows={n_rows} but the file has {len(rows)} data rows; "
                     "the data were used")
    if n_cols is not None and n_cols != width:
        notes.append(f"header says nColumns={n_cols} but the file has {width} columns (time "
                     "included); the data were used")
    flag = meta.get("inDegrees")
    if flag is None:
        notes.append("header has no inDegrees entry; assumed radians (inDegrees=no)")
        in_degrees = False
    elif flag.strip().lower() in ("yes", "true", "1"):
        in_degrees = True
    elif flag.strip().lower() in ("no", "false", "0"):
        in_degrees = False
    else:
        raise MotionError(f"inDegrees={flag!r}; expected yes or no", source=path, where="header")

    # state paths → coordinate names; /speed columns to their own table
    labels, value_cols, speed_labels, speed_cols = [], [], [], []
    for i, lab in enumerate(file_labels[1:]):
        m = _STATE_SPEED.match(lab)
        if m:
            speed_labels.append(m.group(1))
            speed_cols.append(i)
            continue
        m = _STATE_VALUE.match(lab)
        labels.append(m.group(1) if m else lab)
        value_cols.append(i)
    if any(_STATE_VALUE.match(lab) for lab in file_labels[1:]):
        notes.append("column labels are state paths; /jointset/<joint>/<coordinate>/value was "
                     "shortened to <coordinate>")
    for group in (labels, speed_labels):
        if len(set(group)) != len(group):
            dup = sorted({g for g in group if group.count(g) > 1})
            raise MotionError(f"state paths give duplicate coordinate names {', '.join(dup)}",
                              source=path, where=f"line {label_line + 1}")
    speeds = None
    if speed_cols:
        notes.append(f"{len(speed_cols)} /speed state columns were moved to the table's "
                     "'speeds' table")
        speeds = CoordinateTable(time, tuple(speed_labels), values[:, speed_cols], in_degrees,
                                 str(path), name, meta)
    values = values[:, value_cols]

    if _holds_coordinates(name, file_labels):
        suspicious, unit_notes = _flag_units(labels, values, in_degrees)
        notes.extend(unit_notes)
    else:
        suspicious = []
    bad = ~np.isfinite(values)
    if bad.any():
        col = int(np.flatnonzero(bad.any(axis=0))[0])
        row = int(np.flatnonzero(bad[:, col])[0])
        notes.append(f"{int(bad.sum())} values are NaN or infinite (first: column {labels[col]} "
                     f"at t = {time[row]:.6g} s); converting or checking this motion refuses them")
    if comments:
        meta = dict(meta, comments="\n".join(comments))
    return CoordinateTable(time, tuple(labels), values, in_degrees, str(path), name, meta,
                           tuple(notes), tuple(suspicious), speeds)


def _is_number(text: str) -> bool:
    try:
        _parse_float(text)
        return True
    except ValueError:
        return False


def _fmt(x: float) -> str:
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Inf" if x > 0 else "-Inf"
    return repr(float(x))  # shortest text that reads back to the same double


def format_sto(table: CoordinateTable, *, in_degrees: bool | None = None,
               rotational: Sequence[str] | None = None, name: str | None = None,
               metadata: dict[str, str] | None = None) -> str:
    """The text :func:`write_sto` writes; ``metadata``: extra ``key=value``
    header entries (read back into ``CoordinateTable.metadata``)."""
    data = np.asarray(table.data, float)
    target = table.in_degrees if in_degrees is None else bool(in_degrees)
    if target != table.in_degrees:
        if rotational is None:
            raise ValueError("changing the angle unit needs rotational=<labels of the rotational "
                             "columns>")
        factor = 180.0 / math.pi if target else math.pi / 180.0
        scale = np.array([factor if lab in set(rotational) else 1.0 for lab in table.labels])
        data = data * scale
    header = [
        (name or table.name or "ocp").splitlines()[0],
        "version=1",
        f"nRows={table.n_frames}",
        f"nColumns={len(table.labels) + 1}",
        f"inDegrees={'yes' if target else 'no'}",
        *(f"{k}={v}" for k, v in (metadata or {}).items()),
        "endheader",
        "\t".join(("time",) + table.labels),
    ]
    # repr of a finite float is _fmt's text; mapped straight it takes a third of the time.
    fmt = repr if np.isfinite(data).all() and np.isfinite(table.time).all() else _fmt
    body = ["\t".join(map(fmt, [t] + row)) for t, row in zip(table.time.tolist(), data.tolist())]
    return "\n".join(header + body) + "\n"


def write_sto(path: str | os.PathLike, table: CoordinateTable, *, in_degrees: bool | None = None,
              rotational: Sequence[str] | None = None, name: str | None = None,
              metadata: dict[str, str] | None = None) -> Path:
    """Write ``table`` as an OpenSim storage file (atomically).

    The header is the classic one OpenSim's Storage and TimeSeriesTable both
    read: name line, ``version=1``, ``nRows``, ``nColumns`` (time included),
    ``inDegrees``, ``endheader``; then tab-separated labels and rows with
    full double precision.  ``in_degrees`` defaults to the table's unit; asking
    for the other unit converts the ``rotational`` columns.
    """
    return atomic_write_text(path, format_sto(table, in_degrees=in_degrees,
                                              rotational=rotational, name=name, metadata=metadata))
