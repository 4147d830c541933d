"""Numeric command-line values, each with its range (argparse ``type=``).

A value outside its range is one line naming the flag and the range, before
any work, so that a typo (``--points 98100``) never runs for minutes:

=============  ==========================  ======================================
flag           range                       why the bound
=============  ==========================  ======================================
--t0, --t1     finite, |t| ≤ 1e6 s         a time in the motion (11 days at most)
--points       2 … 20000                   20000 points take ~1 h on the default model
--mass         0 < m ≤ 1000 kg             a child to a giant, not a typo
=============  ==========================  ======================================
"""
from __future__ import annotations

import argparse
import math

MAX_TIME_S = 1e6
MIN_POINTS, MAX_POINTS = 2, 20000
MAX_MASS_KG = 1000.0


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def seconds(text: str) -> float:
    """A time in seconds."""
    value = _float(text)
    if abs(value) > MAX_TIME_S:
        raise argparse.ArgumentTypeError(f"{text} s is not a time in a motion (|t| ≤ {MAX_TIME_S:g} s)")
    return value


def points(text: str) -> int:
    """A number of evaluation points."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not MIN_POINTS <= value <= MAX_POINTS:
        raise argparse.ArgumentTypeError(f"{value} is outside {MIN_POINTS}…{MAX_POINTS}")
    return value


def mass_kg(text: str) -> float:
    """A body mass in kilograms."""
    value = _float(text)
    if not 0 < value <= MAX_MASS_KG:
        raise argparse.ArgumentTypeError(f"{text} kg is outside 0 < mass ≤ {MAX_MASS_KG:g} kg")
    return value


def cutoff_hz(text: str) -> float:
    """A low-pass cut-off frequency."""
    value = _float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text} Hz is not a cut-off frequency (> 0 Hz)")
    return value
