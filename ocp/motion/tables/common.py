"""What every kind of table shares: frozen arrays, time windows, rates and
the message for a missing column."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ...errors import MotionError


#: Tolerance used when a time window is compared with time stamps that files
#: print with 4-8 decimals.
TIME_TOLERANCE = 1e-6


def frozen_array(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)  # a private copy, so freezing never touches the caller's array
    a.setflags(write=False)
    return a


def read_lines(path, kind: str) -> list[str]:
    """The text lines of a motion file (undecodable bytes replaced: the
    parser then names the line), or one MotionError for a missing file, a
    folder or an unreadable file; ``kind`` names what was expected."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise MotionError("file not found", source=path) from None
    except IsADirectoryError:
        raise MotionError(f"is a directory, not a {kind} file", source=path) from None
    except OSError as exc:
        raise MotionError(f"cannot read: {(exc.strerror or str(exc)).lower()}", source=path) from None
    head = text[:4096]
    if "\x00" in head or head.count("\ufffd") > 0.05 * max(len(head), 1):
        # Its bytes echoed in a parse error would be noise on the terminal.
        raise MotionError(f"holds binary data, not the text of a {kind} file", source=path, where="line 1")
    return text.splitlines()


def fmt_time(t: float) -> str:
    return f"{t:.6g} s"


def missing_message(kind: str, missing: Sequence[str], available: Sequence[str]) -> str:
    shown = ", ".join(available[:12]) + (", ..." if len(available) > 12 else "")
    return (f"has no {kind} {', '.join(repr(m) for m in missing)}; "
            f"it has {len(available)}: {shown}")


def check_increasing(time: np.ndarray, source, lines=None, kind: str = "row") -> None:
    """Refuse time stamps that do not increase strictly, naming the first
    offending row (``lines[k]``: the file line of row k, when known)."""
    time = np.asarray(time, float)
    if time.size < 2:
        return
    steps = np.diff(time)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size == 0:
        return
    k = int(bad[0]) + 1
    what = "repeats" if time[k] == time[k - 1] else "goes back from"
    where = f"line {lines[k]}" if lines is not None else f"{kind} {k + 1}"
    more = f"; {bad.size - 1} more such {kind}s follow" if bad.size > 1 else ""
    raise MotionError(f"time does not increase strictly: {kind} {k + 1} has t = {time[k]:.8g} s, "
                      f"which {what} t = {time[k - 1]:.8g} s of the {kind} before{more}",
                      source=source, where=where)


def rate(time: np.ndarray) -> float:
    # Mean spacing, not the median: GRF files round their time stamps to 4
    # decimals (0.0017, 0.0033 ...), which makes single steps unrepresentative.
    if time.size < 2 or time[-1] == time[0]:
        return float("nan")
    return float((time.size - 1) / (time[-1] - time[0]))


def window_mask(time: np.ndarray, t0: float, t1: float, source, kind: str,
                tolerance: float = TIME_TOLERANCE) -> np.ndarray:
    if t1 < t0:
        raise MotionError(f"window [{t0}, {t1}] s is empty; give t0 <= t1", source=source)
    mask = (time >= t0 - tolerance) & (time <= t1 + tolerance)
    if not mask.any():
        raise MotionError(f"no {kind} lies in the window {t0:g}–{t1:g} s; the data cover "
                          f"{time[0]:.6g}–{time[-1]:.6g} s", source=source)
    return mask
