"""The one way wbc reads a YAML file: strict, bounded, and every failure a clear error.

Every YAML file wbc reads (scenarios, ``robot.yaml``, ROS ``map.yaml``) goes through
:func:`load_mapping`. It

* reads at most ``max_bytes`` bytes and decodes them as strict UTF-8 ("not UTF-8 text");
* parses with PyYAML's safe schema (no Python objects), plus YAML 1.2's floats without a dot
  (``1e-3``, which YAML 1.1 reads as a string);
* refuses more than :data:`MAX_ALIASES` aliases and documents whose alias-expanded size exceeds
  :data:`MAX_NODES` nodes (an "alias bomb" of a few KB would otherwise expand to gigabytes),
  nesting deeper than :data:`MAX_DEPTH`, scalars longer than :data:`MAX_SCALAR_CHARS`
  characters and integers beyond 64 bits;
* refuses duplicate keys in a mapping, naming both lines (YAML says keys are unique; PyYAML
  silently keeps the last one);
* turns every tag error (``!!float a``, ``!!bool x``, ``!!timestamp x``, an empty ``!!int``) into
  a message with the line and column and what the tag expects;
* says "empty" for an empty document and names the type of a top level that is not a mapping.

Errors are built by the caller's ``fail(message)`` so each file kind raises its own member of
the :mod:`wbc.errors` family (``ScenarioError``, ``RobotDescriptionError``...).

:class:`FieldReader` is the typed access to the loaded mapping every loader shares: numbers in
ranges, vectors, strings, booleans, mappings with known keys (unknown ones get "did you mean").
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Collection, Mapping
from pathlib import Path
from typing import Any, Literal, overload

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

__all__ = ["MAX_ALIASES", "MAX_DEPTH", "MAX_FILE_BYTES", "MAX_NODES", "MAX_SCALAR_CHARS",
           "FieldReader", "closest_hint", "load_mapping", "load_text", "show"]

MAX_FILE_BYTES = 4 << 20  # [bytes] 4 MiB: the demo is 5 KB, 10,000 objects about 1 MB
MAX_ALIASES = 64  # aliases (*name) per document
MAX_NODES = 1_000_000  # values (nodes) of the document with every alias expanded
MAX_DEPTH = 32  # nesting of collections (a scenario needs about 6)
MAX_SCALAR_CHARS = 65_536  # characters of one scalar
_INT_BOUND = 2**63  # |int| < 2**63

Fail = Callable[[str], Exception]

# YAML 1.2 core-schema floats with an exponent ("1e-3", "1.5e3"); YAML 1.1 (PyYAML) requires a
# dot and a signed exponent and would read these as strings.
_FLOAT_EXPONENT = re.compile(
    r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _LimitError(yaml.YAMLError):
    """A bound of this module was exceeded (reported with the mark where it happened)."""

    def __init__(self, message: str, mark: Any = None):
        super().__init__(message)
        self.problem = message
        self.problem_mark = mark


class _Resolver(Resolver):
    pass


_Resolver.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXPONENT,
                                list("-+0123456789."))


class _Composer(Composer):
    """PyYAML's composer with bounds on aliases, nesting depth and scalar length."""

    def compose_document(self):
        self._aliases = 0
        self._depth = 0
        self._nodes = 0
        return super().compose_document()

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _LimitError(f"more than {MAX_ALIASES} aliases (*name); write the values "
                                  f"out", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        self._nodes += 1
        if self._depth > MAX_DEPTH:
            raise _LimitError(f"nested deeper than {MAX_DEPTH} levels",
                              self.peek_event().start_mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if isinstance(node, ScalarNode) and len(node.value) > MAX_SCALAR_CHARS:
            raise _LimitError(f"a value of {len(node.value)} characters; at most "
                              f"{MAX_SCALAR_CHARS}", node.start_mark)
        return node


def _wrap_scalar(tag: str, construct: Callable) -> Callable:
    """A scalar constructor whose failures (ValueError, KeyError...) become ConstructorErrors."""
    expected = {"int": "an integer", "float": "a number", "bool": "true or false",
                "null": "null or nothing", "timestamp": "a date or date-time (2024-01-31)",
                "binary": "base64 text", "str": "text"}.get(tag.rsplit(":", 1)[-1], tag)

    def wrapped(self: SafeConstructor, node: Node) -> Any:
        if not isinstance(node, ScalarNode):
            raise ConstructorError(None, None, f"tag {node.tag} expects {expected}, got a "
                                   f"{'list' if isinstance(node, SequenceNode) else 'mapping'}",
                                   node.start_mark)
        try:
            value = construct(self, node)
        except ConstructorError:
            raise
        except Exception as exc:  # PyYAML's scalar constructors raise whatever parsing raised
            raise ConstructorError(None, None, f"{node.value[:40]!r} is not {expected} (tag "
                                   f"{node.tag})", node.start_mark) from exc
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= _INT_BOUND:
            raise ConstructorError(None, None, f"integer {node.value[:40]!r} is out of range "
                                   f"(|n| < 2**63)", node.start_mark)
        return value

    return wrapped


class _Constructor(SafeConstructor):
    """Safe constructor with duplicate-key detection and error-safe scalar tags."""

    yaml_constructors = dict(SafeConstructor.yaml_constructors)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:
                    raise ConstructorError("while constructing a mapping", node.start_mark,
                                           "a list or mapping cannot be a key",
                                           key_node.start_mark) from None
                line = key_node.start_mark.line + 1
                if first is not None:
                    raise ConstructorError(None, None, f"duplicate key {show(key)} (first at "
                                           f"line {first}, again at line {line})",
                                           key_node.start_mark)
                seen[key] = line
        return super().construct_mapping(node, deep=deep)


for _tag, _fn in list(SafeConstructor.yaml_constructors.items()):
    if _tag and _tag.rsplit(":", 1)[-1] in {"int", "float", "bool", "null", "timestamp",
                                             "binary", "str"}:
        _Constructor.add_constructor(_tag, _wrap_scalar(_tag, _fn))


class _PyLoader(Reader, Scanner, Parser, _Composer, _Constructor, _Resolver):
    def __init__(self, stream: str):
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        _Composer.__init__(self)
        _Constructor.__init__(self)
        _Resolver.__init__(self)


try:  # libyaml's parser (10x faster) for the events; composing and constructing stay in Python
    from yaml._yaml import CParser

    class _CLoader(_Composer, _Constructor, _Resolver, CParser):
        def __init__(self, stream: str):
            CParser.__init__(self, stream)
            _Composer.__init__(self)
            _Constructor.__init__(self)
            _Resolver.__init__(self)

        def get_single_node(self):
            return _Composer.get_single_node(self)

    _Loader: type = _CLoader
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    _Loader = _PyLoader


def _expanded_size(root: Node) -> int:
    """Nodes in the document with every alias expanded (each shared node counted per use)."""
    size: dict[int, int] = {}
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:  # iterative post-order over the DAG, memoised per node
        node, done = stack.pop()
        if id(node) in size:
            continue
        children = ([c for pair in node.value for c in pair] if isinstance(node, MappingNode)
                    else list(node.value) if isinstance(node, SequenceNode) else [])
        if done or not children:
            size[id(node)] = 1 + sum(size[id(c)] for c in children)
            continue
        stack.append((node, True))
        stack.extend((c, False) for c in children if id(c) not in size)
    return size[id(root)]


def load_text(text: str, fail: Fail) -> Any:
    """Parse YAML text under the same limits as a file (aliases, nodes, depth, integer range).

    Args:
        text: The YAML document (e.g. a ``--set PATH=VALUE`` value).
        fail: Builds the caller's exception from a message.

    Returns:
        The value (None for an empty document).
    """
    loader = None
    try:
        loader = _Loader(text)
        node = loader.get_single_node()
        # Without aliases the document has exactly the nodes composed; with them, expand.
        if node is not None and (loader._nodes if loader._aliases == 0
                                 else _expanded_size(node)) > MAX_NODES:
            raise _LimitError(f"holds more than {MAX_NODES:,} values once aliases (*name) are "
                              f"expanded", node.start_mark)
        doc = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise fail(f"not valid YAML: {_yaml_reason(exc, text)}") from None
    except RecursionError:  # pragma: no cover - MAX_DEPTH stops nesting long before
        raise fail(f"not valid YAML: nested deeper than {MAX_DEPTH} levels") from None
    finally:
        if loader is not None:
            loader.dispose()
    return doc


def load_mapping(path: str | Path, fail: Fail, *, max_bytes: int = MAX_FILE_BYTES
                 ) -> dict[str, Any]:
    """Read a YAML file whose top level must be a mapping.

    Args:
        path: The file.
        fail: Builds the caller's exception from a message (the message does not repeat the
            path; the caller's error adds it).
        max_bytes: Largest accepted file size [bytes].

    Returns:
        The mapping (plain dicts, lists, str, int, float, bool, None, dates).

    Raises:
        The exception ``fail`` builds, for a missing, oversized, non-UTF-8, malformed, empty
        or non-mapping file, with the line and column where the YAML parser knows them.
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise fail("file not found") from None
    except IsADirectoryError:
        raise fail("is a folder, expected a file") from None
    except OSError as exc:
        raise fail(f"cannot be read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise fail(f"larger than {max_bytes} bytes")
    try:
        text = data.decode("utf-8-sig", errors="strict")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise fail(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line})") from None
    doc = load_text(text, fail)
    if doc is None:
        raise fail("the file is empty (expected a YAML mapping of fields)")
    if not isinstance(doc, dict):
        raise fail(f"expected a YAML mapping of fields at the top level, got "
                   f"{_kind(doc)} {show(doc)}")
    return doc


def _yaml_reason(exc: yaml.YAMLError, text: str) -> str:
    if isinstance(exc, yaml.reader.ReaderError):
        line = text[:exc.position].count("\n") + 1
        return f"line {line}: character U+{exc.character:04X} is not allowed in YAML text"
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    return where + (f"{problem} ({context})" if context and "mapping" not in problem
                    and "duplicate" not in problem else problem)


def _kind(value: Any) -> str:
    return {list: "a list", str: "text", int: "a number", float: "a number",
            bool: "a boolean"}.get(type(value), type(value).__name__)


# ------------------------------------------------------------------------------ messages
def show(value: Any, limit: int = 80) -> str:
    """A short YAML rendering of a value for an error message (at most ``limit`` chars)."""
    if isinstance(value, str):
        text = repr(value[:limit])
    else:
        try:
            text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
        except yaml.YAMLError:
            text = repr(value)
        if text.endswith("..."):
            text = text[:-3].strip()
    return text if len(text) <= limit else text[:limit - 3] + "..."


def closest_hint(key: str, allowed: Collection[str]) -> str:
    """``" (did you mean 'x'?)"`` for the allowed name closest to ``key``, or ``""``."""
    match = difflib.get_close_matches(key[:100], sorted(allowed), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _join(a: str, b: str) -> str:
    return f"{a}.{b}" if a else b


# ------------------------------------------------------------------------------ typed access
class FieldReader:
    """Typed access to a loaded YAML mapping; every failure names the dotted field path.

    Args:
        fail: ``fail(field_path, message)`` builds the caller's exception.
    """

    def __init__(self, fail: Callable[[str, str], Exception]):
        self.fail = fail

    def mapping(self, value: Any, where: str, allowed: set[str] | frozenset[str] | None,
                required: set[str] | frozenset[str] = frozenset()) -> Mapping[str, Any]:
        """A mapping whose keys are all ``allowed`` (any string keys for None) and include
        every ``required`` key."""
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected a mapping, got {show(value)}")
        for key in value:
            if allowed is None:
                if not isinstance(key, str) or not key or len(key) > 256:
                    raise self.fail(where, f"expected names as keys, got {show(key)}")
            elif key not in allowed:
                raise self.fail(_join(where, str(key)[:100]),
                                f"unknown key{closest_hint(str(key), allowed)}; expected one of:"
                                f" {', '.join(sorted(allowed))}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(_join(where, key), "missing (required)")
        return value

    def number(self, value: Any, where: str, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False) -> float:
        """A finite number in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value):
            raise self.fail(where, f"expected a number, got {show(value)}")
        if value < lo or value > hi or (lo_open and value <= lo):
            if hi == math.inf:
                rng = f"{'>' if lo_open else '>='} {lo:g}"
            else:
                rng = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise self.fail(where, f"expected a number {rng}, got {show(value)}")
        return float(value)

    def positive(self, value: Any, where: str, hi: float = math.inf) -> float:
        """A finite number in ``(0, hi]``."""
        return self.number(value, where, 0.0, hi, lo_open=True)

    def integer(self, value: Any, where: str, lo: int, hi: int) -> int:
        """An integer in ``[lo, hi]`` (not a boolean, not a float)."""
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.fail(where, f"expected an integer in [{lo}, {hi}], got {show(value)}")
        return value

    @overload
    def vector(self, value: Any, where: str, n: Literal[2], positive: bool = False,
               bound: float = math.inf) -> tuple[float, float]: ...

    @overload
    def vector(self, value: Any, where: str, n: Literal[3], positive: bool = False,
               bound: float = math.inf) -> tuple[float, float, float]: ...

    @overload
    def vector(self, value: Any, where: str, n: int, positive: bool = False,
               bound: float = math.inf) -> tuple[float, ...]: ...

    def vector(self, value: Any, where: str, n: int, positive: bool = False,
               bound: float = math.inf) -> tuple[float, ...]:
        """``n`` finite numbers of magnitude <= ``bound`` (and > 0 with ``positive``)."""
        kind = "positive numbers" if positive else "numbers"
        ok = (isinstance(value, (list, tuple)) and len(value) == n
              and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                      and math.isfinite(x) and abs(x) <= bound and (x > 0 or not positive)
                      for x in value))
        if not ok:
            limit = "" if bound == math.inf else (
                f" <= {bound:g}" if positive else f" in [{-bound:g}, {bound:g}]")
            raise self.fail(where, f"expected {n} {kind}{limit}, got {show(value)}")
        return tuple(float(x) for x in value)

    def string(self, value: Any, where: str, choices: tuple[str, ...] | None = None,
               max_len: int = 256) -> str:
        """A non-empty string of at most ``max_len`` characters (one of ``choices``)."""
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"expected a non-empty string, got {show(value)}")
        if choices is not None and value not in choices:
            raise self.fail(where, f"expected one of {', '.join(choices)}, got {show(value)}")
        if len(value) > max_len:
            raise self.fail(where, f"expected at most {max_len} characters, got {len(value)}")
        return value

    def boolean(self, value: Any, where: str) -> bool:
        """``true`` or ``false``."""
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {show(value)}")
        return value

    def items(self, value: Any, where: str, max_items: int) -> list:
        """A list of at most ``max_items`` entries (nothing or null is an empty list)."""
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list, got {show(value)}")
        if len(value) > max_items:
            raise self.fail(where, f"expected at most {max_items} entries, got {len(value)}")
        return value
