"""Bounded YAML reading: every input file is parsed once, with limits enforced before expansion.

A YAML file can be small and still describe an enormous structure: nested anchors and
aliases (a "billion laughs") multiply on every level.  :func:`load_yaml` reads at most
:data:`MAX_BYTES`, composes the node graph (libyaml's C parser when available), and
before any Python object is built checks on that graph

* the number of alias references (:data:`MAX_ALIASES`),
* the size of the structure *as if* every alias were expanded (:data:`MAX_NODES`),
  computed on the shared graph without expanding it,
* the nesting depth (:data:`MAX_DEPTH`) and the absence of recursive aliases.

Every failure — unreadable file, not UTF-8, malformed YAML, a bound exceeded — is one
:class:`~screwdq.errors.InputError` line naming the file.
"""
from __future__ import annotations

import re

import yaml

from screwdq.errors import InputError

from .input_file import read_input

MAX_BYTES = 8 * 1024 * 1024
"""Largest file read (8 MiB; a 50-joint table with dynamics is ~10 kB)."""
MAX_ALIASES = 1000
"""Most alias references (``*name`` and merge keys) in one file."""
MAX_NODES = 2_000_000
"""Most YAML nodes after (virtual) alias expansion."""
MAX_DEPTH = 64
"""Deepest nesting of sequences/mappings."""

_FLOAT_FLOOR = 1.7976931348623157e308   # the largest float: an integer beyond it is no number we can use


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """Safe loading, stricter than PyYAML's: a key given twice in one mapping is an error (PyYAML
    keeps the last), an integer beyond any float is an error (``float()`` would overflow later),
    and ``1.0e6``/``1e6`` (no exponent sign; YAML 1.2's floats) are numbers, not strings."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    if key in seen:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"duplicate key {key!r} (first at line {seen[key] + 1})",
                            key_node.start_mark)
                    seen[key] = key_node.start_mark.line
                except TypeError:   # an unhashable key: PyYAML's own error follows
                    break
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):
        value = super().construct_yaml_int(node)
        if abs(value) > _FLOAT_FLOOR:
            raise yaml.constructor.ConstructorError(
                None, None, f"integer of {len(str(abs(value)))} digits is beyond any float", node.start_mark)
        return value


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?"
               r"|[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?"
               r"|[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+)$"),
    list("-+0123456789."))


def _prescan(text: str, label: str) -> int:
    """Bound nesting depth and alias count on the event stream (flat: no recursion, no nodes);
    returns the number of aliases.

    Runs before composing because libyaml's composer recurses per nesting level and a
    deep enough ``[[[[…`` crashes the interpreter instead of raising.
    """
    parser = _Loader(text)
    try:
        depth = aliases = 0
        while parser.check_event():
            event = parser.get_event()
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise InputError(f"{label}: nested deeper than {MAX_DEPTH} levels")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
            elif isinstance(event, yaml.AliasEvent):
                aliases += 1
                if aliases > MAX_ALIASES:
                    raise InputError(f"{label}: more than {MAX_ALIASES} YAML alias references; refused")
        return aliases
    finally:
        parser.dispose()


def _check_graph(root: yaml.Node, label: str) -> None:
    """Bound aliases, expanded size and depth of a composed node graph (iterative, no expansion)."""
    def children(node):
        if isinstance(node, yaml.SequenceNode):
            return list(node.value)
        if isinstance(node, yaml.MappingNode):
            return [x for kv in node.value for x in kv]
        return []

    size: dict[int, int] = {}     # id(node) -> expanded node count, once finished
    on_path: set[int] = set()
    aliases = 0
    stack = [(root, iter(children(root)), 1)]
    on_path.add(id(root))
    seen = {id(root)}
    while stack:
        node, it, depth = stack[-1]
        child = next(it, None)
        if child is None:
            stack.pop()
            on_path.discard(id(node))
            total = 1 + sum(size[id(c)] for c in children(node))
            if total > MAX_NODES:
                raise InputError(f"{label}: expands to more than {MAX_NODES} YAML nodes "
                                 "(nested aliases); refused")
            size[id(node)] = total
            continue
        cid = id(child)
        if cid in on_path:
            raise InputError(f"{label}: recursive YAML alias (a structure containing itself)")
        if cid in seen:
            aliases += 1
            if aliases > MAX_ALIASES:
                raise InputError(f"{label}: more than {MAX_ALIASES} YAML alias references; refused")
            continue
        seen.add(cid)
        if depth + 1 > MAX_DEPTH:
            raise InputError(f"{label}: nested deeper than {MAX_DEPTH} levels")
        on_path.add(cid)
        stack.append((child, iter(children(child)), depth + 1))


def load_yaml(path: str, what: str = "YAML file") -> object:
    """Read and parse one YAML file under the bounds of this module.

    ``what`` names the kind of file in messages (``"screw table"``, ``"robot file"``).
    An empty file gives ``None``.  Raises :class:`~screwdq.errors.InputError`.
    """
    label = f"{what} {path}"
    raw = read_input(path, what, MAX_BYTES)   # a regular file of at most 8 MiB; never blocks
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{label} is not UTF-8 text (expected YAML)") from None
    loader = _Loader(text)
    try:
        aliases = _prescan(text, label)
        node = loader.get_single_node()
        if node is None:
            return None
        if aliases:  # without aliases nothing expands: the graph is the text, already bounded
            _check_graph(node, label)
        return loader.construct_document(node)
    except InputError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or getattr(exc, "context", None)
        detail = f": {' '.join(str(problem).split())}" if problem else ""
        raise InputError(f"malformed YAML in {label}{where}{detail}") from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. a date 2020-13-45
        msg = " ".join(str(exc).split())[:120]
        raise InputError(f"malformed YAML in {label}: {msg}") from None
    except RecursionError:
        raise InputError(f"{label}: nested too deeply") from None
    finally:
        loader.dispose()
