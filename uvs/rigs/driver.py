"""A spec's ``rig.driver``: ``"path/to/file.py:factory"`` (relative to the spec) or
``"package.module:factory"``, called with ``rig.options`` as keyword arguments."""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uvs.rigs.contract import RigError, actuators_of


def split(driver: str) -> tuple[str, str]:
    """``(source, factory)`` of a driver string; :class:`RigError` when it has no factory."""
    source, sep, factory = driver.rpartition(":")
    if not sep or not source or not factory.isidentifier():
        raise RigError(f"rig.driver: {driver!r} is not 'file.py:factory' or "
                       f"'package.module:factory'")
    return source, factory


def source_path(driver: str, base: Path) -> Path | None:
    """The file a driver names (None for a module), resolved against ``base``."""
    source, _ = split(driver)
    if not source.endswith(".py"):
        return None
    path = Path(source)
    return path if path.is_absolute() else (base / path)


def factory_of(driver: str, base: Path) -> Callable[..., Any]:
    """The factory a driver string names."""
    source, name = split(driver)
    path = source_path(driver, base)
    if path is not None:
        if not path.is_file():
            raise RigError(f"rig.driver: {path} is not a file")
        module_name = f"uvs_rig_{abs(hash(str(path.resolve())))}"
        spec = importlib.util.spec_from_file_location(module_name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # the user's file: any error is theirs, named
            sys.modules.pop(module_name, None)
            raise RigError(f"rig.driver: importing {path} raised {type(exc).__name__}: "
                           f"{exc}") from None
    else:
        try:
            module = importlib.import_module(source)
        except ImportError as exc:
            raise RigError(f"rig.driver: no module {source!r} ({exc})") from None
        except Exception as exc:
            raise RigError(f"rig.driver: importing {source} raised {type(exc).__name__}: "
                           f"{exc}") from None
    factory = getattr(module, name, None)
    if not callable(factory):
        raise RigError(f"rig.driver: {source} has no callable {name!r}")
    return factory


def build_rig(driver: str, options: dict[str, Any], base: Path) -> Any:
    """The rig the driver's factory makes from ``options``, checked against the contract."""
    factory = factory_of(driver, base)
    try:
        rig = factory(**options)
    except Exception as exc:
        raise RigError(f"rig.driver: {driver} raised {type(exc).__name__}: {exc} "
                       f"(rig.options: {sorted(options)})") from None
    actuators_of(rig, "rig")
    return rig
