"""Output destinations, checked before any work starts: the right kind, creatable, writable,
not one of the command's inputs. Each refusal is an :class:`OutputError` naming the option.

The checks create missing parent folders and probe them with a file that is removed at once,
so that a place the operating system will refuse (read-only, ``/proc``, no permission, even for
root) is found before a run, not after it.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterable
from pathlib import Path

from uvs.errors import UvsError

NAME_MAX = 255  # bytes in one path component on every common filesystem
PATH_MAX = 4096


class OutputError(UvsError):
    """A destination that cannot be written: names the option, the path and why."""

    def __init__(self, option: str, path: object, problem: str):
        shown = str(path).replace("\0", "\\0")
        super().__init__(f"{option} {shown}: {problem}")


def _names(option: str, path: str) -> None:
    if "\0" in path:
        raise OutputError(option, path, "the path contains a NUL byte")
    if not path:
        raise OutputError(option, path, "empty path")
    if len(os.fsencode(path)) > PATH_MAX:
        raise OutputError(option, path[:40] + "...", f"longer than {PATH_MAX} bytes")
    for part in Path(path).parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise OutputError(option, path, f"the name {part[:24]!r}... is longer than "
                              f"{NAME_MAX} bytes")


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def _make_folder(option: str, shown: Path, folder: Path) -> None:
    """Create ``folder`` (and parents) and prove a file can be created in it."""
    probe = folder
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise OutputError(option, shown, f"{probe} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".uvs-probe-", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OutputError(option, shown, f"cannot create files in {folder}: "
                          f"{exc.strerror or exc}") from None


def check_file(option: str, path: str | Path, inputs: Iterable[str | Path] = (),
               suffixes: Iterable[str] | None = None) -> Path:
    """A file to be (over)written by ``option``: refused when it is a folder or a device, not
    writable, in a place where files cannot be created, with a suffix not in ``suffixes``, or
    the same file as one of ``inputs``."""
    _names(option, str(path))
    p = Path(path)
    if suffixes is not None:
        allowed = tuple(suffixes)
        if p.suffix.lower() not in allowed:
            raise OutputError(option, p, f"unsupported file type {p.suffix or '(none)'!r}; "
                              f"use {', '.join(allowed)}")
    for given in inputs:
        if p.exists() and _same(p, Path(given)):
            raise OutputError(option, p, f"is the input {given}: refusing to overwrite it")
    if os.path.lexists(p):
        mode = os.stat(p).st_mode if p.exists() else 0
        if stat.S_ISDIR(mode):
            raise OutputError(option, p, "is a folder (give a file name)")
        if not stat.S_ISREG(mode):
            raise OutputError(option, p, "exists and is not a regular file")
        try:
            with open(p, "ab"):
                pass
        except OSError as exc:
            raise OutputError(option, p, f"not writable: {exc.strerror or exc}") from None
        return p
    _make_folder(option, p, p.parent if str(p.parent) else Path("."))
    return p


def check_folder(option: str, path: str | Path) -> Path:
    """A folder that ``option`` writes files into (created if missing)."""
    _names(option, str(path))
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(option, p, "exists and is not a folder")
    _make_folder(option, p, p)
    return p
