"""Reading spec text safely: a regular file of bounded size, UTF-8, and YAML that refuses
duplicate keys and bounds nesting and alias expansion.

The only module that imports yaml. Every refusal is a :class:`SpecError` naming the file and,
where it has one, the line.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import yaml

from uvs.errors import SpecError

MAX_BYTES = 1 << 20  # a spec is a page of text; 1 MiB leaves room for long vertex lists
MAX_DEPTH = 32  # nesting of mappings and lists
MAX_NODES = 200_000  # scalars, lists and mappings after expanding every alias


def read_text(path: str | Path) -> str:
    """The file's text: refused unless it is a regular file of at most ``MAX_BYTES`` of UTF-8
    (a FIFO or a device is never opened for a blocking read)."""
    where = str(path)
    if "\0" in where:
        raise SpecError(where.replace("\0", "\\0"), "", "the path contains a NUL byte")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise SpecError(where, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise SpecError(where, "", f"{kind} (a spec is a YAML text file)")
        if info.st_size > MAX_BYTES:
            raise SpecError(where, "", f"{info.st_size} bytes: larger than the {MAX_BYTES} bytes "
                            "a spec may have")
        chunks, size = [], 0
        while size <= MAX_BYTES:
            block = os.read(fd, 1 << 16)
            if not block:
                break
            chunks.append(block)
            size += len(block)
        data = b"".join(chunks)
    except OSError as exc:
        raise SpecError(where, "", f"cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_BYTES:
        raise SpecError(where, "", f"larger than the {MAX_BYTES} bytes a spec may have")
    return decode(data, where)


def decode(data: bytes, where: str) -> str:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise SpecError(where, "", f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                        f"{exc.start}, line {line}); save the spec as UTF-8") from None
    if "\0" in text:
        raise SpecError(where, "", "not text (it contains NUL bytes)")
    return text


class _Refused(yaml.MarkedYAMLError):
    pass


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that counts nesting and the expanded size, and refuses duplicate keys."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        mark = self.peek_event().start_mark
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(problem=f"nested deeper than {MAX_DEPTH} levels", problem_mark=mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        size = self._sizes.get(id(node))
        if size is None:  # a new node (an alias returns one already counted)
            size = 1
            if isinstance(node, yaml.SequenceNode):
                size += sum(self._sizes.get(id(v), 1) for v in node.value)
            elif isinstance(node, yaml.MappingNode):
                size += sum(self._sizes.get(id(k), 1) + self._sizes.get(id(v), 1)
                            for k, v in node.value)
            self._sizes[id(node)] = size  # ids stay valid: the tree holds every node
        if size > MAX_NODES:
            raise _Refused(problem=f"expands to more than {MAX_NODES} values (aliases "
                           "repeated inside aliases?)", problem_mark=mark)
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _value in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # an unhashable key: the constructor says so itself
                if first is not key_node:
                    raise _Refused(problem=f"duplicate key '{key}' (first at line "
                                   f"{first.start_mark.line + 1})",
                                   problem_mark=key_node.start_mark)
        return super().construct_mapping(node, deep)


def load_yaml(text: str, where: str) -> Any:
    """Parse YAML text strictly; a :class:`SpecError` names the line and the problem."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise SpecError(where, "", f"not valid YAML: {at}{problem}") from None
    except RecursionError:
        raise SpecError(where, "", "not valid YAML: nested too deeply") from None
