"""OpenSim/Motion Analysis .trc marker files.

Layout: line 1 ``PathFileType ...``; line 2 the header keys (DataRate,
CameraRate, NumFrames, NumMarkers, Units, OrigDataRate, ...); line 3 their
values; line 4 ``Frame#  Time  <marker>\\t\\t\\t<marker> ...``; line 5 the
``X1 Y1 Z1 ...`` row; then (after optional blank lines) one row per frame.

Quirks handled: runs of tabs between header values (Moco's markers_walk.trc
uses double tabs), padded numbers, frame times that are not multiples of
1/rate (the Time column is used as given), empty fields or short rows for
missing markers (NaN), NumFrames/NumMarkers that disagree with the data
(warning; the data win).  Units mm, cm, m (also dm, in) are converted to metres.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import MotionError
from .tables.common import check_increasing, read_lines
from .tables.markers import MarkerTable, check_marker_units, describe_gaps

UNIT_TO_METRES = {"mm": 1e-3, "millimeters": 1e-3, "cm": 1e-2, "dm": 0.1, "m": 1.0,
                  "meters": 1.0, "in": 0.0254, "inches": 0.0254}
def _fields(line: str) -> list[str]:
    return [f.strip() for f in line.rstrip("\r\n").split("\t")]


def _number(text: str, path: Path, where: str) -> float:
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        if text.lower() in ("nan", "-nan", "-nan(ind)", "1.#qnan"):
            return math.nan
        raise MotionError(f"{text!r} is not a number", source=path, where=where) from None


def read_trc(path: str | os.PathLike) -> MarkerTable:
    """Read a .trc file into a :class:`MarkerTable` (metres)."""
    path = Path(path)
    lines = read_lines(path, ".trc")
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise MotionError("not a .trc file: expected 'PathFileType' on line 1 and 5 header lines",
                          source=path, where="line 1")
    notes: list[str] = []

    keys = [k for k in _fields(lines[1]) if k]
    values = [v for v in _fields(lines[2]) if v]
    if len(values) != len(keys):
        raise MotionError(f"{len(values)} header values for {len(keys)} header keys on line 2",
                          source=path, where="line 3")
    header = dict(zip(keys, values))
    try:
        rate = float(header.get("DataRate") or header["CameraRate"])
    except (KeyError, ValueError):
        raise MotionError("header needs a numeric DataRate", source=path, where="line 3") from None
    if not (math.isfinite(rate) and rate > 0):
        raise MotionError(f"DataRate is {rate:g}; expected a positive number of frames per second",
                          source=path, where="line 3")
    unit_text = header.get("Units", "")
    scale = UNIT_TO_METRES.get(unit_text.lower())
    if scale is None:
        raise MotionError(f"Units {unit_text!r} not understood; expected mm, cm or m",
                          source=path, where="line 3")

    names_line = _fields(lines[3])
    if len(names_line) < 2 or names_line[0].lower() not in ("frame#", "frame") \
            or names_line[1].lower() != "time":
        raise MotionError("line 4 must start with 'Frame#' and 'Time' followed by marker names",
                          source=path, where="line 4")
    names = [n for n in names_line[2:] if n]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise MotionError(f"duplicate marker names {', '.join(dup)}", source=path, where="line 4")
    m = len(names)
    coord_labels = [c for c in _fields(lines[4])[2:] if c]
    if coord_labels and len(coord_labels) != 3 * m:
        notes.append(f"line 5 has {len(coord_labels)} X/Y/Z labels for {m} marker names; the "
                     "names on line 4 were used")
    declared_m = header.get("NumMarkers")
    if declared_m is not None and declared_m.isdigit() and int(declared_m) != m:
        notes.append(f"header says NumMarkers={declared_m} but line 4 names {m} markers; the "
                     "names were used")

    width = 2 + 3 * m
    times, rows, row_lines = [], [], []
    for k in range(5, len(lines)):
        line = lines[k]
        if not line.strip():
            continue
        fields = _fields(line) if "\t" in line else line.split()
        while len(fields) > width and fields[-1] == "":
            fields.pop()
        if len(fields) > width:
            raise MotionError(f"row has {len(fields)} fields, expected at most {width} (Frame#, "
                              f"Time and 3 per marker for {m} markers)", source=path,
                              where=f"line {k + 1}")
        fields += [""] * (width - len(fields))
        where = f"line {k + 1}"
        t = _number(fields[1], path, where)
        if math.isnan(t):
            frame = _number(fields[0], path, where)
            if math.isnan(frame):
                raise MotionError("row has neither a time nor a frame number", source=path,
                                  where=where)
            t = (frame - 1) / rate
        times.append(t)
        row_lines.append(k + 1)
        rows.append([_number(f, path, where) for f in fields[2:]])
    if not rows:
        raise MotionError("no data rows after the header", source=path)
    declared_n = header.get("NumFrames")
    if declared_n is not None and declared_n.isdigit() and int(declared_n) != len(rows):
        notes.append(f"header says NumFrames={declared_n} but the file has {len(rows)} rows; "
                     "the rows were used")
    positions = np.array(rows, float).reshape(len(rows), m, 3) * scale
    check_marker_units(positions, unit_text, scale, path, "line 3", "Units on line 3")
    time = np.array(times)
    if not np.all(np.isfinite(time)):
        k = int(np.flatnonzero(~np.isfinite(time))[0])
        raise MotionError("time is not a finite number", source=path, where=f"line {row_lines[k]}")
    check_increasing(time, path, row_lines)
    gaps = describe_gaps(time, names, positions)
    if gaps:
        notes.append(gaps)
    return MarkerTable(time, tuple(names), positions, rate, str(path), unit_text, header,
                       tuple(notes))
