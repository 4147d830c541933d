"""A scenario's ``sweep``: dotted keys with lists of values, expanded into
independent runs (every combination, in the order the keys are written).

    sweep:
      changes.preset: [skinny, macho, more_macho]
      options.solver.hessian: [exact, gauss-newton]

gives six runs, labelled ``preset=skinny,hessian=exact`` and so on; each
label is the run's folder under the scenario's result folder.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import re

from ..config import _Located
from ..errors import ScenarioError

#: Keys a sweep cannot vary: they say which file and which runs this is.
FIXED = ("name", "sweep", "extends")
_SAFE = re.compile(r"[^A-Za-z0-9._=+-]+")


def _label_value(value, index: int) -> str:
    if isinstance(value, dict) and len(value) == 1:
        value = next(iter(value.values()))          # {builtin: walk}, {slope_deg: 30}: its value
    if isinstance(value, (str, int, float, bool)) and not isinstance(value, dict):
        text = str(value).rsplit("/", 1)[-1]
        return _SAFE.sub("_", text)[:40] or str(index + 1)
    return str(index + 1)


def _labels(key: str, values: list, source, where: str) -> list[str]:
    """Each value's part of its runs' folder names: unique, since two runs
    in one folder would overwrite each other.  The same value twice is a
    mistake; values whose short forms meet (files of one name in two
    folders, texts alike in their first 40 characters) are told apart by
    their place in the list."""
    for i, value in enumerate(values):
        for j in range(i):
            # (true and 1 are equal in Python, not in a scenario)
            if type(values[j]) is type(value) and values[j] == value:
                raise ScenarioError(f"lists {value!r} twice (values {j + 1} and {i + 1}): the two "
                                    "runs would be the same run in the same folder", source=source, where=where)
    labels = [_label_value(v, i) for i, v in enumerate(values)]
    while len(set(labels)) < len(labels):      # a place appended can meet another value's label
        labels = [f"{t}-{i + 1}" if labels.count(t) > 1 else t for i, t in enumerate(labels)]
    return labels


#: A run's label is a folder name (255 bytes; its staging folder ".LABEL.partial" needs nine more).
LABEL_BYTES = 160


def _fit(label: str) -> str:
    """``label``, or, past :data:`LABEL_BYTES`, its start and a digest of the
    whole (so that distinct labels stay distinct)."""
    if len(label.encode()) <= LABEL_BYTES:
        return label
    head = label.encode()[:LABEL_BYTES - 13].decode(errors="ignore")
    return f"{head}-{hashlib.sha256(label.encode()).hexdigest()[:12]}"


def _set(tree: dict, dotted: str, value) -> None:
    node = tree
    parts = dotted.split(".")
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            child = _Located({}, {})
            node[part] = child
        node = child
    node[parts[-1]] = copy.deepcopy(value)


def expand_sweep(data: dict, lines: dict, source):
    """(label, tree, lines) of every run; one run labelled "" without a sweep."""
    sweep = data.get("sweep")
    base = {k: v for k, v in data.items() if k != "sweep"}
    if sweep is None:
        yield "", _Located(base, getattr(data, "lines", {})), lines
        return
    where = f"sweep (line {lines.get('sweep')})"
    if not isinstance(sweep, dict) or not sweep:
        raise ScenarioError("expected a mapping of dotted keys to lists of values, e.g. "
                            "'changes.preset: [skinny, macho]'", source=source, where=where)
    keys = list(sweep)
    for key in keys:
        at = f"sweep.{key} (line {lines.get(f'sweep.{key}')})"
        if not isinstance(key, str) or not re.fullmatch(r"[A-Za-z_][\w-]*(\.[A-Za-z_][\w-]*)*", key):
            raise ScenarioError("expected a dotted key such as changes.preset", source=source, where=at)
        if key.split(".")[0] in FIXED:
            raise ScenarioError(f"'{key.split('.')[0]}' cannot be swept", source=source, where=at)
        if not isinstance(sweep[key], list) or not sweep[key]:
            raise ScenarioError(f"expected a non-empty list of values, got {sweep[key]!r}",
                                source=source, where=at)
    labels = {key: _labels(key, sweep[key], source, f"sweep.{key} (line {lines.get(f'sweep.{key}')})")
              for key in keys}
    for combo in itertools.product(*(list(enumerate(sweep[k])) for k in keys)):
        tree = copy.deepcopy(_Located(base, getattr(data, "lines", {})))
        point_lines = dict(lines)
        parts = []
        for key, (i, value) in zip(keys, combo):
            _set(tree, key, value)
            line = lines.get(f"sweep.{key}")
            for k in [k for k in point_lines if k == key or k.startswith(key + ".") or k.startswith(key + "[")]:
                del point_lines[k]
            if line is not None:
                point_lines[key] = f"{line}, sweep.{key}[{i}]"
            parts.append(f"{key.rsplit('.', 1)[-1]}={labels[key][i]}")
        yield _fit(",".join(parts)), tree, point_lines
