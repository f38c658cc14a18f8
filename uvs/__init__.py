"""uvs: uncalibrated visual servoing after Spratling & Cipolla.

The public Python face (docs/api.md) is :mod:`uvs.api`, reached from here: ``uvs.run``,
``uvs.load_spec``, ``uvs.load_servo``, ``uvs.controller``, ``uvs.actuators``, ``uvs.omega``,
``uvs.run_rig``, ``uvs.read_log`` and the record types. It is loaded on first use, so that
``import uvs`` (and every stage that reads ``uvs.__version__``) stays light.
"""

__version__ = "0.1.0"


def __getattr__(name: str):
    import importlib

    api = importlib.import_module("uvs.api")
    if name in api.__all__:
        return getattr(api, name)
    raise AttributeError(f"module 'uvs' has no attribute {name!r}")


def __dir__() -> list[str]:
    import importlib

    return sorted(["__version__", *importlib.import_module("uvs.api").__all__])
