"""The body a motion's import fitted, taken by every command that reads the
motion with a model (convert, inverse, analyze) unless ``--as-given``."""
from __future__ import annotations

import sys
from pathlib import Path

from ..motion.fitted_body import recorded_body
from ..motion.sto import read_sto

AS_GIVEN_HELP = "use MODEL as it is, not the body the motion's import fitted (recorded in its header)"


def model_source(model: str, motion, *, as_given: bool, doing: str) -> str:
    """The model to use with ``motion``: the body fitted at import when the
    motion records one and ``model`` is what the import started from
    (:mod:`ocp.motion.fitted_body`), unless ``as_given``; said on stderr
    (``doing``: "converting", "checking", ...)."""
    path = Path(motion) if motion is not None else None
    if as_given or path is None or path.suffix.lower() not in (".mot", ".sto") or not path.is_file():
        return model
    body = recorded_body(read_sto(path).metadata, path, model)
    if body is None:
        return model
    print(f"ocp: {path}: {doing} on the body fitted at import, {body} (--as-given uses "
          f"'{model}' as it is)", file=sys.stderr)
    return str(body)
