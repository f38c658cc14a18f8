"""The package imports downwards only: no import cycle, and no module imports a stage of the
pipeline above its own."""

import ast
from pathlib import Path

import uvs

ROOT = Path(uvs.__file__).parent

# From the bottom up. The vocabulary is the modules at the top of uvs/ (errors, geometry,
# records, layout, ramp, vectors): every stage may use them, they use no stage.
# api is the public face (uvs.api, reached lazily from the package as uvs.run, ...).
LAYERS = ["vocabulary", "vision", "world", "robots", "servo", "baselines", "rigs", "spec",
          "log", "runs", "bench", "plots", "api", "cli"]
VOCABULARY = {"uvs", "uvs.errors", "uvs.geometry", "uvs.records", "uvs.layout", "uvs.ramp",
              "uvs.vectors"}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path, known: set[str]) -> set[str]:
    """uvs modules imported anywhere in ``path`` (functions included: a deferred import is
    still a dependency)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # ``from uvs.servo import noise`` depends on the module uvs.servo.noise only
            subs = [f"{node.module}.{a.name}" for a in node.names]
            names = [s for s in subs if s in known] or [node.module]
            if len(names) < len(subs):  # names that are not modules come from the package
                names.append(node.module)
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        out |= {n for n in names if n in known}
    return out


def layer_of(module: str) -> int:
    """Index in LAYERS of a module's stage (``uvs.world.sim`` -> world)."""
    if module in VOCABULARY or module == "uvs.__main__":
        return 0 if module != "uvs.__main__" else len(LAYERS)
    stage = module.split(".")[1]
    assert stage in LAYERS, f"{module}: uvs/{stage} is neither a stage nor vocabulary"
    return LAYERS.index(stage)


def graph() -> dict[str, set[str]]:
    files = {module_name(p): p for p in ROOT.rglob("*.py")}
    known = set(files)
    return {name: imports_of(path, known) - {name} for name, path in files.items()}


def test_no_import_cycle():
    edges = graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(edges[node]):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        stack.pop()
        state[node] = 2

    for name in sorted(edges):
        if name not in state:
            visit(name)
    assert len(edges) > 30  # the walk saw the package


def test_stages_import_downwards_only():
    upward = [f"{name} imports {dep}" for name, deps in sorted(graph().items())
              for dep in sorted(deps) if layer_of(dep) > layer_of(name)]
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_the_vocabulary_stays_at_the_top_of_uvs():
    # uvs/api.py is the public face, the top layer: the one top-level module that is not
    top = sorted(p.stem for p in ROOT.glob("*.py")
                 if p.stem not in ("__init__", "__main__", "api"))
    assert len(top) <= 8, top
    assert {f"uvs.{name}" for name in top} <= VOCABULARY, top


def test_the_layer_check_sees_an_upward_import(tmp_path):
    """A top-level module importing a stage counts as upward (the check can fail)."""
    assert layer_of("uvs.world.sim") > layer_of("uvs.records")
    assert layer_of("uvs.vision.contours") < layer_of("uvs.world.sim")
    bad = tmp_path / "bad.py"
    bad.write_text("from uvs.world.sim import Scene\n")
    deps = imports_of(bad, {"uvs.world.sim"})
    assert deps == {"uvs.world.sim"} and layer_of("uvs.world.sim") > layer_of("uvs.geometry")


def test_a_point_run_imports_no_scipy(tmp_path):
    """scipy's import is 0.3 s of a process: a logged run of point features needs none of it
    (rotations are plain floats with scipy's bits, tests/test_geometry.py)."""
    import subprocess
    import sys

    code = ("import sys\nfrom pathlib import Path\nfrom uvs.runs.session import logged_run\n"
            "from uvs.spec.schema import load_spec\n"
            f"spec, text = load_spec({str(ROOT.parent / 'experiments/fig3a.yaml')!r})\n"
            f"logged_run(spec, text, Path({str(tmp_path / 'run.mcap')!r}))\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]", out.stdout
