"""Reading YAML inputs (scenario files, ``--set`` values) at a bounded cost, with one-line errors.

Loading stays :class:`yaml.SafeLoader`-based (no tag constructs an arbitrary
object) and adds the limits a hostile file needs:

* a size cap (:data:`MAX_FILE_BYTES`, :data:`MAX_VALUE_CHARS` for a ``--set`` value),
  checked before anything is parsed;
* an expansion cap (:data:`MAX_NODES`): aliases share nodes, so a file of a few
  hundred bytes can stand for billions of values ("billion laughs"); the composed
  document is measured with every alias expanded, and recursive aliases are refused;
* a nesting cap (:data:`MAX_DEPTH`);
* a duplicated key in any mapping is an error (PyYAML keeps the last silently);
* YAML 1.1's other integer and float notations are refused, not read: hexadecimal (``0x1F``),
  octal (``0o17``, ``017``), binary (``0b101``) and base 60 (``1:30:00``, which YAML 1.1 reads as
  5400): ``power_W: 0x1F`` meant as text or as 31 W is ambiguous, so the value must be written in
  decimal (``31``) or quoted (``"0x1F"``);
* only a regular file is read (a FIFO or a device is refused before it is opened for reading,
  :mod:`mdep_env.safe_io`).

Every failure is a :class:`YAMLInputError` whose message is one line:
``<source>:<line>:<column>: <problem>``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from mdep_env.safe_io import UnsafeInputError, read_bytes

__all__ = [
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "MAX_VALUE_CHARS",
    "YAMLInputError",
    "is_small",
    "key_lines",
    "load_yaml_file",
    "load_yaml_text",
]

MAX_FILE_BYTES = 1_000_000
"""Largest YAML file read, bytes (the shipped scenarios are ~3 kB)."""

MAX_VALUE_CHARS = 10_000
"""Longest ``--set`` value, characters."""

MAX_NODES = 100_000
"""Most YAML nodes (scalars, sequences, mappings) in a document with every alias expanded."""

MAX_DEPTH = 64
"""Deepest nesting of sequences and mappings."""

_MERGE_TAG = "tag:yaml.org,2002:merge"
# YAML 1.1 notations read as numbers that YAML 1.2 (and a reader of the file) would not: refused
_ODD_INT = re.compile(r"^[-+]?(0[xob]|0[0-7_]+$|[0-9][0-9_]*(:[0-5]?[0-9])+$)")
_ODD_FLOAT = re.compile(r"^[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+\.")


class YAMLInputError(ValueError):
    """A YAML input is too large, malformed, uses a forbidden tag or repeats a key (one-line message)."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _where(source: str, mark: Any) -> str:
    if mark is None:
        return source
    return f"{source}:{mark.line + 1}:{mark.column + 1}"


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader that measures the composed document and refuses duplicated keys."""

    _depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        # refuse deep nesting while composing: the parser is lazy, so nothing past the limit is read
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH + 1:
                raise yaml.composer.ComposerError(
                    None, None, f"nesting deeper than {MAX_DEPTH} levels; not allowed", self.peek_event().start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> yaml.Node | None:
        node = super().compose_document()
        if node is not None:
            _check_expansion(node)
        return node

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        if _ODD_INT.match(node.value):
            raise yaml.constructor.ConstructorError(
                None, None,
                f"{node.value[:40]!r} is a YAML 1.1 hexadecimal, octal, binary or base-60 number; not read: "
                "write it in decimal, or quote it for text",
                node.start_mark,
            )
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        if _ODD_FLOAT.match(node.value):
            raise yaml.constructor.ConstructorError(
                None, None,
                f"{node.value[:40]!r} is a YAML 1.1 base-60 number; not read: write it in decimal, or quote it for text",
                node.start_mark,
            )
        return super().construct_yaml_float(node)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue  # '<<' merges are meant to be overridden by the keys beside them
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # an unhashable key: SafeConstructor reports it
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicated key {str(key_node.value)[:80]!r} (first at line {first.start_mark.line + 1}); "
                        "allowed each key once per mapping",
                        key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)
_BoundedLoader.add_constructor("tag:yaml.org,2002:float", _BoundedLoader.construct_yaml_float)


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a document past :data:`MAX_NODES` expanded nodes, :data:`MAX_DEPTH` levels, or with a cycle."""
    size: dict[int, int] = {}  # id(node) -> expanded node count of its subtree
    on_path: set[int] = set()
    # iterative post-order walk: (node, depth, children_done)
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 0, False)]
    while stack:
        node, depth, done = stack.pop()
        nid = id(node)
        if done:
            on_path.discard(nid)
            total = 1
            for child in _children(node):
                total += size[id(child)]
                if total > MAX_NODES:
                    raise yaml.composer.ComposerError(
                        None,
                        None,
                        f"the document expands to more than {MAX_NODES} values (aliases counted at every "
                        "use); allowed at most that",
                        node.start_mark,
                    )
            size[nid] = total
            continue
        if nid in size:
            continue
        if nid in on_path:
            raise yaml.composer.ComposerError(
                None, None, "recursive alias (a node that contains itself); not allowed", node.start_mark
            )
        if depth > MAX_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f"nesting deeper than {MAX_DEPTH} levels; not allowed", node.start_mark
            )
        on_path.add(nid)
        stack.append((node, depth, True))
        for child in _children(node):
            if id(child) not in size:
                stack.append((child, depth + 1, False))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def load_yaml_text(text: str | bytes, source: str) -> Any:
    """Parse one YAML document with the limits of this module.

    Parameters
    ----------
    text : str or bytes
        The document.
    source : str
        What to call it in errors (a file path, ``--set laser.power_W``).

    Raises
    ------
    YAMLInputError
        One line naming ``source`` (and the line and column where YAML gives them).
    """
    loader = None
    try:
        loader = _BoundedLoader(text)
        return loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "malformed YAML"
        if isinstance(exc, yaml.constructor.ConstructorError) and "could not determine a constructor" in str(
            exc.problem
        ):
            problem += " (only plain YAML is read: no !!python/... or other custom tags)"
        raise YAMLInputError(f"{_where(source, mark)}: {_one_line(problem)}") from None
    except yaml.YAMLError as exc:
        raise YAMLInputError(f"{source}: {_one_line(str(exc))}") from None
    except RecursionError:
        raise YAMLInputError(f"{source}: nesting too deep to parse; allowed at most {MAX_DEPTH} levels") from None
    except ValueError as exc:
        if "Exceeds the limit" in str(exc):  # Python converts at most 4300 digits
            raise YAMLInputError(f"{source}: an integer of more than 4300 digits; not allowed") from None
        raise YAMLInputError(f"{source}: {_one_line(str(exc))[:200]}") from None
    finally:
        if loader is not None:
            loader.dispose()


def load_yaml_file(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Read and parse a YAML file of at most ``max_bytes`` bytes (see :func:`load_yaml_text`).

    Only a regular file is read (:func:`mdep_env.safe_io.read_bytes`: a FIFO would block, a
    device never end); its size is checked before parsing, so a huge file costs nothing.
    """
    p = Path(path)
    try:
        raw = read_bytes(p, max_bytes)
    except UnsafeInputError as exc:
        raise YAMLInputError(str(exc)) from None
    except OSError as exc:
        raise YAMLInputError(f"{p}: cannot be read ({exc.strerror or type(exc).__name__})") from None
    return load_yaml_text(raw, str(p))


def key_lines(path: str | Path) -> dict[str, int]:
    """Line (1-based) of each top-level key and each ``section.key`` of a YAML file; {} if it does not parse.

    Used to put a line number on a validation error that names a field.
    """
    try:
        raw = read_bytes(path, MAX_FILE_BYTES)
        root = yaml.compose(raw, Loader=yaml.SafeLoader)
    except (OSError, yaml.YAMLError, RecursionError, ValueError):  # UnsafeInputError is a ValueError
        return {}
    out: dict[str, int] = {}
    if not isinstance(root, yaml.MappingNode):
        return out
    for k, v in root.value:
        if not isinstance(k, yaml.ScalarNode):
            continue
        out.setdefault(str(k.value), k.start_mark.line + 1)
        if isinstance(v, yaml.MappingNode):
            for k2, _ in v.value:
                if isinstance(k2, yaml.ScalarNode):
                    out.setdefault(f"{k.value}.{k2.value}", k2.start_mark.line + 1)
    return out


def is_small(value: Any, max_items: int = 1000) -> bool:
    """Whether ``value`` (nested lists/dicts) holds at most ``max_items`` items counted with repetition."""
    count = 0
    stack = [value]
    while stack:
        v = stack.pop()
        count += 1
        if count > max_items:
            return False
        if isinstance(v, Mapping):
            stack.extend(v.keys())
            stack.extend(v.values())
        elif isinstance(v, (list, tuple)):
            stack.extend(v)
    return True
