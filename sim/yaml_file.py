"""Reading a configuration file (a scenario, a biome) as YAML, strictly: a bounded size, UTF-8 text, no
duplicate keys, a bounded number of nodes (aliases counted as often as they are used) and every problem one
line naming the file and, for syntax, the line and column."""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from sim.inputs import show

MAX_FILE_BYTES = 256_000
"""Largest configuration file read (bytes); the bundled ones are a few kB."""
MAX_VALUES = 30_000
"""Most separators (``,`` ``:`` ``-`` ``[`` ``{`` and line ends) a file may hold: a bound on its values,
known before it is parsed (the pure-Python parser takes ~25 us a value)."""
MAX_LOAD_BYTES, MAX_LOAD_VALUES = 1_000_000, 40_000
"""What one validation (a scenario, the scenarios it pretrains on and their biome files) may read in all."""
MAX_DEPTH = 64
"""Deepest nesting of lists and mappings a file may have."""
MAX_NODES = 100_000
"""Most YAML nodes a file may expand to (scalars, lists and mappings, each alias counted as its target)."""


class YamlFileError(ValueError):
    """A file that is not usable YAML; the message names the file and where it is wrong."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping that names one key twice (the last one would silently win) and
    nesting deeper than MAX_DEPTH (stopped as it is read, before the parser's cost grows with it)."""

    depth = 0

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # '<<': merged (and overridable) by the safe loader
                continue
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, list | dict) or key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate or unusable key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _expanded_size(node: yaml.Node, memo: dict[int, int]) -> int:
    """Nodes under ``node`` with every alias expanded (memoised: a billion laughs is counted, not walked)."""
    if id(node) in memo:
        return memo[id(node)]
    memo[id(node)] = 1  # a recursive alias counts once more per visit at most
    if isinstance(node, yaml.SequenceNode):
        size = 1 + sum(_expanded_size(child, memo) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        size = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
    else:
        size = 1
    memo[id(node)] = size
    return size


def _where(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    return f"line {mark.line + 1}, column {mark.column + 1}: {problem}" if mark else problem


def read_yaml(path: Path, what: str = "file") -> Any:
    """The parsed contents of a YAML file; raises YamlFileError (one line: the file and the problem)."""
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise YamlFileError(f"{path}: {size:,} bytes, larger than a {what} may be ({MAX_FILE_BYTES:,})")
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlFileError(f"{path}: not UTF-8 text (byte {exc.start}): not a {what}") from None
    except OSError as exc:
        raise YamlFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    values = sum(text.count(c) for c in ",:-[{\n")
    if values > MAX_VALUES:
        raise YamlFileError(f"{path}: {values:,} separators, more values than a {what} may hold ({MAX_VALUES:,})")
    _spend(path, size, values, what)
    if _flow_depth(text) > MAX_DEPTH:
        raise YamlFileError(f"{path}: brackets nested deeper than {MAX_DEPTH} levels: not a {what}")
    try:
        nodes, data = _parse(text)
    except yaml.YAMLError as exc:
        raise YamlFileError(f"{path}: not valid YAML: {_where(exc)}") from None
    except RecursionError:
        raise YamlFileError(f"{path}: nested too deeply to be a {what}") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise YamlFileError(f"{path}: unusable value: {str(exc).splitlines()[0]}") from None
    if nodes > MAX_NODES:
        raise YamlFileError(f"{path}: expands to more than {MAX_NODES:,} YAML nodes: not a {what}")
    return data


def read_mapping(path: Path, what: str, fields: str) -> dict:
    """``read_yaml`` of a file that must hold a mapping (of ``fields`` fields); YamlFileError otherwise."""
    raw = read_yaml(path, what)
    if not isinstance(raw, dict):
        raise YamlFileError(f"{path}: expected a mapping of {fields} fields, got {type(raw).__name__}")
    return raw


def read_model(path: Path, model, what: str, error: type[ValueError]):
    """A YAML file holding one mapping, validated as the pydantic ``model``; ``error`` with one line naming the
    file (and the field) otherwise."""
    try:
        raw = read_mapping(path, what, what)
    except YamlFileError as exc:
        raise error(str(exc)) from None
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        raise error(f"{path}: {first_problem(exc)}") from None


def read_model_cached(path: Path, model, what: str, error: type[ValueError]):
    """``read_model``, cached while the file is unchanged (its resolved path, mtime and size)."""
    stat = path.stat()
    return _read_model_cached(path.resolve(), stat.st_mtime_ns, stat.st_size, model, what, error)


@lru_cache(maxsize=256)
def _read_model_cached(path: Path, mtime_ns: int, size: int, model, what: str, error: type[ValueError]):
    return read_model(path, model, what, error)


def bundled_or_file(name: str, directory: Path, what: str, bundled: list[str]) -> Path:
    """``directory/NAME.yaml`` when ``name`` is bundled there, else ``name`` as a path to a file; ValueError
    naming both otherwise."""
    path = directory / f"{name}.yaml"
    if not path.is_file():
        path = Path(name)
        if "\0" in name or not path.is_file():
            raise ValueError(f"{what} {show(name)}: neither a bundled {what} ({', '.join(bundled)}) nor a file")
    return path


@dataclass
class ReadBudget:
    """What is left to read (bytes, values) in the current validation."""

    bytes: int = MAX_LOAD_BYTES
    values: int = MAX_LOAD_VALUES


_BUDGET: ContextVar[ReadBudget | None] = ContextVar("yaml_read_budget", default=None)


@contextmanager
def read_budget() -> Iterator[ReadBudget]:
    """Within the block, every ``read_yaml`` draws on one budget (MAX_LOAD_BYTES, MAX_LOAD_VALUES), so a
    scenario naming many large files is refused at once instead of parsed for minutes."""
    token = _BUDGET.set(ReadBudget())
    try:
        yield _BUDGET.get()
    finally:
        _BUDGET.reset(token)


def _spend(path: Path, size: int, values: int, what: str) -> None:
    budget = _BUDGET.get()
    if budget is None:
        return
    budget.bytes -= size
    budget.values -= values
    if budget.bytes < 0 or budget.values < 0:
        raise YamlFileError(f"{path}: with the files read before it, more YAML than one validation may read "
                            f"({MAX_LOAD_BYTES:,} bytes, {MAX_LOAD_VALUES:,} values): too many or too large files")


def _parse(text: str) -> tuple[int, Any]:
    """(expanded node count, contents); the contents are not built when the count is over MAX_NODES."""
    loader = _UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        nodes = 0 if node is None else _expanded_size(node, {})
        return nodes, None if node is None or nodes > MAX_NODES else loader.construct_document(node)
    finally:
        loader.dispose()


def _flow_depth(text: str) -> int:
    """The deepest nesting of [ and { outside quotes and comments (the parser's cost grows with its square,
    so it is measured before parsing)."""
    bare = _QUOTED_OR_COMMENT.sub("", text)
    steps = np.frombuffer(bare.encode(), np.uint8)
    depth = np.cumsum(np.isin(steps, _OPEN).astype(np.int64) - np.isin(steps, _CLOSE))
    return int(depth.max()) if len(depth) else 0


_QUOTED_OR_COMMENT = re.compile(r"'[^']*'|\"(?:[^\"\\]|\\.)*\"|#[^\n]*")
_OPEN, _CLOSE = np.frombuffer(b"[{", np.uint8), np.frombuffer(b"]}", np.uint8)


def first_problem(exc: ValidationError) -> str:
    """A pydantic error as one line: the field's dotted location, the problem and, for a scalar, the value
    given (``1e6`` without a dot is text to YAML 1.1: the commonest surprise)."""
    err = exc.errors()[0]
    loc = ".".join(str(x) for x in err["loc"] if not str(x).startswith("function-"))
    msg = err["msg"].removeprefix("Value error, ")
    given = err.get("input")
    if err["type"] in ("float_type", "int_type", "bool_type", "string_type") and not isinstance(given, dict | list):
        msg += f", got {given!r}"[:80]
        if isinstance(given, str) and _looks_numeric(given):
            msg += (" (YAML reads 1e6 without a dot as text: write 1.0e6)" if "e" in given.lower()
                    else " (a string: drop the quotes)")
    return f"{loc}: {msg}" if loc else msg


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
