"""Read a scenario file: ``extends``, ``${OCP_DATA}``, relative paths, options, sweeps.

The file is read as YAML (:func:`ocp.config.load_yaml`: YAML 1.2 numbers,
the line of every key), then, in this order: ``${NAME}`` in any text is
replaced by the environment variable (``${OCP_DATA}``: the data folder);
paths are made absolute relative to the file that names them; ``extends``
is read the same way and this file's keys laid over it (mappings merged key
by key, anything else replaced); ``options_file`` is laid under ``options``;
and the ``sweep`` expands into one tree per combination of its values.
Each tree becomes a frozen :class:`~ocp.scenario.schema.Scenario`.
"""
from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

from ..config import _Located, from_dict, load_yaml, to_dict
from ..convert.options import ConversionOptions
from ..convert.solve import INVERSE_OPTIONS
from ..errors import ScenarioError
from ..model.store import PROJECT_ROOT
from .schema import Scenario
from .sweep import expand_sweep

MODELS_DIR = PROJECT_ROOT / "models"
#: Keys whose text is a file path (relative to the file that names them).
PATH_KEYS = ("model", "motion.file", "motion.contacts", "motion.import.source",
             "motion.import.skeleton", "motion.import.static", "motion.import.mapping",
             "external_loads", "options_file", "extends")
_VAR = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")


@dataclass(frozen=True)
class Point:
    """One run of a scenario: ``label`` ("" without a sweep, else
    ``key=value,...``), the resolved scenario, and the tree it came from."""
    label: str
    scenario: Scenario
    data: dict

    @property
    def title(self) -> str:
        return f"{self.scenario.name}/{self.label}" if self.label else self.scenario.name


@dataclass(frozen=True)
class Loaded:
    """A scenario file read and checked: its path, the files it read
    (itself, what it extends, option files), the line of every key, and its
    runs (one without a sweep)."""
    path: Path
    files: tuple[Path, ...]
    lines: dict
    points: tuple[Point, ...]
    sweep: dict

    @property
    def name(self) -> str:
        return self.points[0].scenario.name

    def where(self, key: str) -> str:
        line = self.lines.get(key)
        return f"{key} (line {line})" if line else key


def is_model_name(text: str) -> bool:
    """'default' or a bare name of a file in models/ — not a path."""
    return text == "default" or (os.sep not in text and "/" not in text and not Path(text).suffix)


def _get(data, dotted: str):
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None, None
        parent, node = node, node[part]
    return parent, part


def _expand_vars(node, path: str, source: Path, lines: dict):
    """``${NAME}`` → the environment variable, everywhere in the tree."""
    if isinstance(node, dict):
        for k in list(node):
            node[k] = _expand_vars(node[k], f"{path}.{k}" if path else str(k), source, lines)
        return node
    if isinstance(node, list):
        return [_expand_vars(v, f"{path}[{i}]", source, lines) for i, v in enumerate(node)]
    if not isinstance(node, str):
        return node

    def sub(m):
        value = os.environ.get(m.group(1))
        if not value:
            line = lines.get(path.split("[")[0])
            where = f"{path} (line {line})" if line else path
            hint = " (the data folder, e.g. ../shared/data)" if m.group(1) == "OCP_DATA" else ""
            raise ScenarioError(f"${{{m.group(1)}}} is used but the environment variable "
                                f"{m.group(1)} is not set; set it to the folder it stands for{hint}",
                                source=source, where=where)
        return value
    return _VAR.sub(sub, node)


def _resolve_path(text, base: Path):
    if not isinstance(text, str) or not text:
        return text
    return str((base / Path(text).expanduser()).resolve()) if not Path(text).expanduser().is_absolute() \
        else str(Path(text).expanduser())


def _resolve_paths(data: dict, base: Path) -> None:
    """Path keys relative to ``base`` (the folder of the file naming them),
    and the same keys inside the sweep."""
    for dotted in PATH_KEYS:
        parent, key = _get(data, dotted)
        if parent is None or not isinstance(parent[key], str):
            continue
        if dotted == "model" and is_model_name(parent[key]):
            continue
        if dotted == "motion.import.mapping" and not parent[key].lower().endswith((".yaml", ".yml")):
            continue           # a packaged mapping's name
        parent[key] = _resolve_path(parent[key], base)
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        for dotted, values in sweep.items():
            if dotted in PATH_KEYS and isinstance(values, list):
                sweep[dotted] = [v if (dotted == "model" and isinstance(v, str) and is_model_name(v))
                                 else _resolve_path(v, base) for v in values]
            elif dotted == "motion" and isinstance(values, list):
                for v in values:          # whole motions: their own path keys
                    for sub in (k.split(".", 1)[1] for k in PATH_KEYS if k.startswith("motion.")):
                        parent, key = _get(v, sub) if isinstance(v, dict) else (None, None)
                        if parent is None or not isinstance(parent[key], str):
                            continue
                        if sub == "import.mapping" and not parent[key].lower().endswith((".yaml", ".yml")):
                            continue
                        parent[key] = _resolve_path(parent[key], base)


def _motion_mapping(motion: str, line) -> _Located:
    key = "file" if Path(motion).suffix else "builtin"
    return _Located({key: motion}, {key: line})


def _shorthand(data: dict) -> None:
    """``motion: front-kick`` / ``motion: walk.mot`` → the motion mapping,
    at the top and among a sweep's values of ``motion``."""
    motion = data.get("motion")
    lines = data.lines if isinstance(data, _Located) else {}
    if isinstance(motion, str):
        data["motion"] = _motion_mapping(motion, lines.get("motion"))
    sweep = data.get("sweep")
    if isinstance(sweep, dict) and isinstance(sweep.get("motion"), list):
        line = getattr(sweep, "lines", {}).get("motion")
        sweep["motion"] = [_motion_mapping(v, line) if isinstance(v, str) else v for v in sweep["motion"]]


def _line_map(node, prefix: str = "", out: dict | None = None, label: str = "") -> dict:
    out = {} if out is None else out
    if isinstance(node, dict):
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            line = node.lines.get(k) if isinstance(node, _Located) else None
            if line is not None:
                out[path] = f"{line}{label}" if label else line
            _line_map(v, path, out, label)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _line_map(v, f"{prefix}[{i}]", out, label)
    return out


def _merge(base, over):
    """``over`` laid over ``base``: mappings key by key, the rest replaced."""
    if not (isinstance(base, dict) and isinstance(over, dict)):
        return copy.deepcopy(over)
    lines = dict(getattr(base, "lines", {}))
    lines.update(getattr(over, "lines", {}))
    merged = {k: copy.deepcopy(v) for k, v in base.items()}
    for k, v in over.items():
        merged[k] = _merge(merged[k], v) if k in merged else copy.deepcopy(v)
    return _Located(merged, lines)


def _read(path: Path, chain: tuple[Path, ...]) -> tuple[dict, dict, list[Path]]:
    """(tree, line of every key, files read) of ``path`` with what it extends."""
    data = load_yaml(path)
    if not isinstance(data, dict):
        kind = "a list" if isinstance(data, list) else f"{type(data).__name__} {data!r}"
        raise ScenarioError(f"expected a mapping of scenario keys at the top level, got {kind}",
                            source=path, where="line 1")
    if not isinstance(data, _Located):
        raise ScenarioError("the file is empty; expected a mapping of scenario keys (at least "
                            "'motion')", source=path)
    data = _expand_vars(data, "", path, _line_map(data))
    _shorthand(data)
    _resolve_paths(data, path.parent)
    lines = _line_map(data)
    files = [path]
    parent = data.pop("extends", None)
    if parent is None:
        return data, lines, files
    if not isinstance(parent, str):
        raise ScenarioError(f"expected the path of a scenario file, got {parent!r}", source=path,
                            where=f"extends (line {lines.get('extends')})")
    parent = Path(parent)
    if parent in chain or parent == path:
        raise ScenarioError(f"extends {parent.name}, which extends this file again", source=path,
                            where=f"extends (line {lines.get('extends')})")
    if not parent.is_file():
        raise ScenarioError(f"no such scenario file: {parent}", source=path,
                            where=f"extends (line {lines.get('extends')})")
    base, base_lines, base_files = _read(parent, chain + (path,))
    base.pop("name", None)        # a scenario is named by its own file
    labelled = {k: f"{v} of {parent.name}" if "of" not in str(v) else v for k, v in base_lines.items()
                if k != "name"}
    labelled.update(lines)
    return _merge(base, data), labelled, files + base_files


def _options(data: dict, lines: dict, path: Path, files: list[Path]) -> None:
    """``options``: the mode's defaults ← ``options_file`` ← the inline keys."""
    inverse = data.get("mode") == "inverse"
    defaults = to_dict(INVERSE_OPTIONS if inverse else ConversionOptions())
    tree = defaults
    options_file = data.pop("options_file", None)
    if options_file is not None:
        if not isinstance(options_file, str):
            raise ScenarioError(f"expected the path of an options file, got {options_file!r}",
                                source=path, where=f"options_file (line {lines.get('options_file')})")
        if not Path(options_file).is_file():
            raise ScenarioError(f"no such options file: {options_file}", source=path,
                                where=f"options_file (line {lines.get('options_file')})")
        given = load_yaml(options_file)
        if not isinstance(given, dict):
            raise ScenarioError("expected a mapping of conversion options at the top level",
                                source=options_file)
        tree = _merge(tree, given)
        files.append(Path(options_file))
    inline = data.get("options", {})
    if not isinstance(inline, dict):
        raise ScenarioError(f"expected a mapping of conversion options, got {inline!r}",
                            source=path, where=f"options (line {lines.get('options')})")
    data["options"] = _merge(tree, inline)


def load_scenario(path: str | os.PathLike) -> Loaded:
    """Read and check ``path`` (every run of its sweep); errors are one line
    naming the file, the key and its line."""
    path = Path(path).resolve() if Path(path).is_file() else Path(path)
    data, lines, files = _read(path, ())
    if "name" not in data:
        data["name"] = path.stem
    points = []
    for label, tree, point_lines in expand_sweep(data, lines, path):
        _options(tree, point_lines, path, files)
        scenario = from_dict(Scenario, tree, source=path, lines=point_lines,
                             also=("extends", "options_file", "sweep"))
        points.append(Point(label, scenario, tree))
    return Loaded(path, tuple(dict.fromkeys(files)), lines, tuple(points), dict(data.get("sweep") or {}))


def without_figures(loaded: Loaded) -> Loaded:
    """``loaded`` with every run's ``outputs.figures`` set to none."""
    points = tuple(replace(p, scenario=replace(p.scenario, outputs=replace(p.scenario.outputs, figures="none")))
                   for p in loaded.points)
    return replace(loaded, points=points)
