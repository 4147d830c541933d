"""``make bench``: speed of conversion, physics, inverse mode and IK.

Speed targets live here, never in unit tests.  Every section measures in
the same process and reports ratios between methods it ran itself; the
OpenSim peers (MocoInverse, Static Optimization) run as subprocesses in the
same run when the peer environment exists (``make peers-env``), and nothing
is quoted.

    python -m bench            # the full run, about 23 minutes on 2 cores
    python -m bench --quick    # smoke run: small grids, short caps
    python -m bench --only physics inverse

Results: results/bench/latest.json (``--quick``: results/bench/quick.json)
and a table per section on stdout.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

PROJECT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("OCP_SHARED", PROJECT.parent / "shared"))


def table(headers: list[str], rows: list[list]) -> str:
    """A plain text table; floats get 4 significant digits."""
    def cell(v):
        if v is None:
            return "—"
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, float):
            if not math.isfinite(v):
                return str(v)
            if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
                return f"{v:.3e}"
            return f"{v:.4g}"
        return str(v)
    text = [[cell(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in text)) if text else len(h) for i, h in enumerate(headers)]
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    return "\n".join([line(headers), line(["-" * w for w in widths])] + [line(r) for r in text])


def fit_exponent(sizes, seconds) -> float | None:
    """k of seconds ≈ c·size^k, least squares in log–log."""
    import numpy as np
    pts = [(s, t) for s, t in zip(sizes, seconds) if s > 0 and t is not None and t > 0]
    if len(pts) < 2:
        return None
    x, y = np.log(np.array(pts, float)).T
    return float(np.polyfit(x, y, 1)[0])
