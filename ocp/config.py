"""Frozen option trees built from YAML, validated once, written back verbatim.

:func:`from_dict` turns nested mappings into nested frozen dataclasses,
checking every key and type against the dataclass annotations.  A mistake is
reported as one line naming the file, the dotted key path and the line, and
what was expected — e.g. ``run.yaml: solver.hessian (line 7): expected one of
'exact', 'limited-memory', got 'exakt'``; an unknown key or value says what
it was probably meant to be ("did you mean 'tolerance'?").

YAML is read with the YAML 1.2 core schema's scalars, not PyYAML's YAML 1.1
ones: ``1e-6`` and ``1.0e6`` are numbers (1.1 wants a dot and a signed
exponent), only ``true``/``false`` are booleans (not ``yes``, ``no``, ``on``,
``off``), ``010`` is ten (not octal eight), ``1:30`` and ``2001-12-14`` stay
text.
"""
from __future__ import annotations

import dataclasses
import difflib
import keyword
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, Mapping, get_args, get_origin, get_type_hints

import yaml

from .errors import ScenarioError


class Yaml12Loader(yaml.SafeLoader):
    """SafeLoader with the scalars of YAML 1.2's core schema.

    PyYAML follows YAML 1.1, where ``1e-6`` and ``1.0e6`` are strings (a
    float needs a dot and a signed exponent), ``010`` is octal and ``yes``,
    ``no``, ``on``, ``off`` are booleans.  Here, as in YAML 1.2 (and JSON):
    ``1e-6``, ``1.0e6``, ``.5``, ``.inf``, ``-.inf``, ``.nan`` are floats;
    ``010`` is ten, ``0o10`` eight, ``0x10`` sixteen; only ``true``/``false``
    are booleans (``yes``/``no``/``on``/``off`` stay text); dates stay text.
    """


_TAG = "tag:yaml.org,2002:"
Yaml12Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_TAG + "bool", _TAG + "int",
                                                             _TAG + "float", _TAG + "timestamp")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
Yaml12Loader.add_implicit_resolver(_TAG + "bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                   list("tTfF"))
Yaml12Loader.add_implicit_resolver(_TAG + "int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
                                   list("-+0123456789"))
Yaml12Loader.add_implicit_resolver(
    _TAG + "float",
    re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
               r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+.0123456789"))


def _construct_int(loader, node):
    text = loader.construct_scalar(node)
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)


def _construct_float(loader, node):
    text = loader.construct_scalar(node).lower()
    if text.endswith(".inf"):
        return -math.inf if text.startswith("-") else math.inf
    if text == ".nan":
        return math.nan
    return float(text)


def _construct_bool(loader, node):
    return loader.construct_scalar(node).lower() == "true"


Yaml12Loader.add_constructor(_TAG + "int", _construct_int)
Yaml12Loader.add_constructor(_TAG + "float", _construct_float)
Yaml12Loader.add_constructor(_TAG + "bool", _construct_bool)


class _LineLoader(Yaml12Loader):
    """YAML 1.2 loader that remembers the line of every mapping key."""


def _construct_mapping(loader, node, deep=False):
    mapping = {}
    lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if not isinstance(key, (str, int, float, bool)) and key is not None:
            raise ScenarioError(f"a key must be a name, got a {'list' if isinstance(key, list) else 'mapping'} "
                                "(a YAML complex key, '? ...')", where=f"line {key_node.start_mark.line + 1}")
        if key in mapping:
            raise ScenarioError(f"duplicate key '{key}'", where=f"line {key_node.start_mark.line + 1}")
        mapping[key] = loader.construct_object(value_node, deep=deep)
        lines[key] = key_node.start_mark.line + 1
    return _Located(mapping, lines)


class _Located(dict):
    """A dict that knows the source line of each key."""

    def __init__(self, data, lines):
        super().__init__(data)
        self.lines = lines


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_yaml(path: str | Path) -> Any:
    path = Path(path)
    if path.is_dir():
        raise ScenarioError("is a folder; expected a YAML file", source=path)
    if not path.is_file():
        raise ScenarioError("file not found", source=path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"is not UTF-8 text (byte {exc.start}); expected a YAML file",
                            source=path) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror}", source=path) from None
    try:
        data = yaml.load(text, Loader=_LineLoader)
    except ScenarioError as exc:
        raise ScenarioError(exc.what, source=path, where=exc.where) from None
    except RecursionError:
        raise ScenarioError("nested deeper than a scenario can be (hundreds of levels); expected a "
                            "tree of mappings, lists and values", source=path) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if "\\t" in problem or "\t" in problem:
            problem = "a tab character; YAML indents with spaces only"
        raise ScenarioError(f"malformed YAML: {problem}", source=path, where=where) from None
    try:
        cyclic = _cyclic(data)
    except RecursionError:
        raise ScenarioError("nested deeper than a scenario can be (hundreds of levels); expected a "
                            "tree of mappings, lists and values", source=path) from None
    if cyclic:
        raise ScenarioError("a YAML alias contains itself (an anchor used inside its own value, "
                            "'&a [*a]'): expected a tree of mappings, lists and values", source=path)
    return {} if data is None else data


def _cyclic(data) -> bool:
    """Does the loaded tree contain itself (a recursive YAML anchor)?"""
    open_ = set()

    def walk(node) -> bool:
        if not isinstance(node, (dict, list)):
            return False
        if id(node) in open_:
            return True
        open_.add(id(node))
        found = any(walk(v) for v in (node.values() if isinstance(node, dict) else node))
        open_.discard(id(node))
        return found
    return walk(data)


def shown(value) -> str:
    """``value`` as YAML spells it, for messages: null, true, .inf, text in
    quotes, lists and mappings in flow style (a user reads their own file's
    words, not Python's None or True)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {shown(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _describe(tp) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(shown(a) for a in get_args(tp))
    if origin in (tuple, list):
        return "a list"
    if origin in (types.UnionType, typing.Union):
        return " or ".join(_describe(a) for a in get_args(tp))
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", str(tp))


def _convert(value, tp, path: str, lines: Mapping, source):
    def fail(msg):
        line = lines.get(path)
        where = f"{path} (line {line})" if line else path
        raise ScenarioError(msg, source=source, where=where or None)

    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (types.UnionType, typing.Union):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        others = [a for a in args if a is not type(None)]
        if len(others) == 1:        # "X or null": X's own, more precise, message
            return _convert(value, others[0], path, lines, source)
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, path, lines, source)
            except ScenarioError as exc:
                errors.append(exc)
        fail(f"expected {_describe(tp)}, got {shown(value)}")
    if origin is Literal:
        if value not in get_args(tp):
            fail(f"expected {_describe(tp)}, got {shown(value)}{did_you_mean(value, get_args(tp))}")
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            keys = [f.name.rstrip("_") for f in dataclasses.fields(tp) if f.init]
            fail(f"expected a mapping with the keys {', '.join(keys)}, got {shown(value)}")
        return from_dict(tp, value, source=source, prefix=path, lines=lines)
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            fail(f"expected a list, got {shown(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{path}[{i}]", lines, source) for i, v in enumerate(value))
        if len(value) != len(args):
            fail(f"expected a list of {len(args)} items, got {len(value)}")
        return tuple(_convert(v, a, f"{path}[{i}]", lines, source) for i, (v, a) in enumerate(zip(value, args)))
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            fail(f"expected a mapping, got {shown(value)}")
        kt, vt = get_args(tp) or (str, Any)
        return {_convert(k, kt, f"{path}.{k}", lines, source): _convert(v, vt, f"{path}.{k}", lines, source)
                for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "-inf", ".inf", "-.inf"):
                return float(value.strip().replace(".inf", "inf"))
            fail(f"expected a number, got {shown(value)}")
        if math.isnan(value):
            fail("expected a number, got .nan")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            fail(f"expected an integer, got {shown(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            fail(f"expected true or false, got {shown(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            fail(f"expected text, got {shown(value)}")
        return value
    return value


def from_dict(cls, data: Mapping, *, source=None, prefix: str = "", lines: Mapping | None = None,
              also: tuple[str, ...] = ()):
    """Build dataclass ``cls`` from ``data``; unknown keys, wrong types and
    missing required keys are one-line :class:`ScenarioError` s.  ``also``:
    keys a caller took out of ``data`` before (named with the known ones)."""
    all_lines = dict(lines or {})
    if isinstance(data, _Located):
        for k, ln in data.lines.items():   # lines given by the caller win (see ocp/scenario/load.py)
            all_lines.setdefault(f"{prefix}.{k}" if prefix else str(k), ln)
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        name = str(key).replace("-", "_")
        if keyword.iskeyword(name):      # a key such as 'import' is the field 'import_'
            name += "_"
        if name not in fields:
            line = all_lines.get(path)
            where = f"{path} (line {line})" if line else path
            names = [_yaml_name(f) for f in fields] + list(also)
            known = ", ".join(sorted(names))
            raise ScenarioError(f"unknown key{did_you_mean(key, names)}; "
                                f"expected one of: {known}", source=source, where=where)
        kwargs[name] = _convert(value, hints[name], path, all_lines, source)
    missing = [n for n, f in fields.items() if n not in kwargs
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ScenarioError(f"missing required key(s): {', '.join(missing)}", source=source,
                            where=prefix or None)
    try:
        obj = cls(**kwargs)
    except (ValueError, TypeError) as exc:
        what, where = _field_message(str(exc), fields, kwargs, prefix, all_lines, data)
        raise ScenarioError(what, source=source, where=where) from None
    return obj


def _field_message(message: str, fields, given, prefix: str, lines: Mapping,
                   data: Mapping | None = None) -> tuple[str, str | None]:
    """(what, where) of a dataclass's own check: a message that starts with
    one of its fields ("scale must be > 0") is placed at that key, e.g.
    ``changes.muscles[2].scale (line 14): must be > 0``; one that starts with
    a key inside a field ("solver.hessian 'gauss-newton' needs …", a check
    across two settings) at that key's own line in ``data``."""
    first = re.match(r"^'?([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*)'?\s+(.*)$", message)
    if first and first.group(1).split(".")[0] in fields:
        key = f"{prefix}.{first.group(1)}" if prefix else first.group(1)
        what = first.group(2)
    else:
        key, what = prefix, message
    line = lines.get(key) or _nested_line(data, first.group(1) if key != prefix else "") \
        or (lines.get(prefix) if key == prefix else None)
    if line is None and key == prefix and given:     # a check across fields: the first key given
        line = min((lines[f"{prefix}.{k}" if prefix else k] for k in given
                    if (f"{prefix}.{k}" if prefix else k) in lines), default=None, key=_line_number)
    where = f"{key} (line {line})" if key and line else (f"line {line}" if line else key or None)
    return what, where


def _nested_line(data, dotted: str):
    """The line of the key ``a.b.c`` inside ``data``'s nested mappings, if known."""
    parts = dotted.split(".") if dotted else []
    for part in parts[:-1]:
        data = data.get(part) if isinstance(data, Mapping) else None
    return data.lines.get(parts[-1]) if parts and isinstance(data, _Located) else None


def _line_number(line) -> int:
    return int(re.match(r"\d+", str(line)).group())


def _yaml_name(field_name: str) -> str:
    return field_name[:-1] if field_name.endswith("_") and keyword.iskeyword(field_name[:-1]) else field_name


def did_you_mean(word, choices) -> str:
    """ "; did you mean 'x'?" for the closest choice, or ""."""
    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_default(f: dataclasses.Field, value) -> bool:
    if f.default is not dataclasses.MISSING:
        default = f.default
    elif f.default_factory is not dataclasses.MISSING:
        default = f.default_factory()
    else:
        return False
    try:
        return bool(value == default)
    except Exception:           # values whose == is not a truth (arrays): count as set
        return False


def to_dict(obj, *, changed_only: bool = False) -> Any:
    """Plain data (for YAML/JSON) from a dataclass tree; ``changed_only``:
    without the fields at their defaults (at every depth)."""
    if dataclasses.is_dataclass(obj):
        return {_yaml_name(f.name): to_dict(getattr(obj, f.name), changed_only=changed_only)
                for f in dataclasses.fields(obj)
                if not (changed_only and _is_default(f, getattr(obj, f.name)))}
    if isinstance(obj, (tuple, list)):
        return [to_dict(v, changed_only=changed_only) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v, changed_only=changed_only) for k, v in obj.items()}
    if isinstance(obj, float) and math.isinf(obj):
        return "inf" if obj > 0 else "-inf"
    return obj


def dump_yaml(obj, *, changed_only: bool = False) -> str:
    return yaml.safe_dump(to_dict(obj, changed_only=changed_only), sort_keys=False, default_flow_style=None)
