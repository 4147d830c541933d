"""An output file is never one of the command's own inputs.

``--overwrite`` replaces what an earlier run of ocp wrote; pointed at an
input (the capture, the model, a mapping, a setup file), it would destroy the
user's own data: a new user's BVH became a .mot table, and the model given
with ``--model`` the sized one.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import OcpError


def refuse_inputs(out: Path, inputs: dict[str, object]) -> None:
    """One line if ``out`` is (resolves to) one of ``inputs`` (flag → path,
    or a list of paths; absent ones skipped)."""
    if not out.exists():
        return
    target = out.resolve()
    for flag, given in inputs.items():
        for value in given if isinstance(given, (list, tuple)) else [given]:
            if value and Path(str(value)).exists() and Path(str(value)).resolve() == target:
                raise OcpError(f"is the {flag} it reads; give another output file (--overwrite "
                               "never replaces an input)", source=out)
