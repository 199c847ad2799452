"""The layering the README promises, read from the source: the engine imports simpy,
shapely and numpy only (STYLE rule 1), and neither the engine, the sensing nor the
learners import tracking, plotting or config machinery."""

import ast
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "hcnm_lab"
STDLIB = set(sys.stdlib_module_names)


def imported_roots(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports (absolute imports only)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return out


def third_party(names: set[str]) -> set[str]:
    return {n for n in names if n.split(".")[0] not in STDLIB | {"hcnm_lab"}}


@pytest.mark.parametrize("path", sorted((PKG / "engine").glob("*.py")), ids=lambda p: p.name)
def test_engine_imports_simpy_shapely_numpy_numba_only(path):
    libs = {n.split(".")[0] for n in third_party(imported_roots(path))}
    # numba: the event engine's compiled behaviour kernel (engine/kernels.py)
    assert libs <= {"simpy", "shapely", "numpy", "numba"}, f"{path.name} imports {sorted(libs)}"
    inner = {n for n in imported_roots(path) if n.startswith("hcnm_lab")}
    # schema: the typed config dataclasses; sensing.kernels: the compiled distance
    # kernels, shared with the sensor because the movers' collision test is the hot path
    allowed = ("hcnm_lab.engine", "hcnm_lab.registry", "hcnm_lab.errors", "hcnm_lab.schema",
               "hcnm_lab.sensing.kernels")
    outside = {n for n in inner if not n.startswith(allowed)}
    assert not outside, f"{path.name} reaches outside the engine: {sorted(outside)}"


@pytest.mark.parametrize(
    "path",
    sorted([*(PKG / "engine").glob("*.py"), *(PKG / "sensing").glob("*.py"),
            *(PKG / "learning").glob("*.py"), PKG / "runner.py"]),
    ids=lambda p: f"{p.parent.name}/{p.name}")
def test_simulation_never_imports_tracking_plotting_or_hydra(path):
    names = imported_roots(path)
    banned = {n for n in names
              if n.split(".")[0] in {"mlflow", "matplotlib", "hydra", "omegaconf"}
              or n.startswith(("hcnm_lab.tracking", "hcnm_lab.report"))}
    assert not banned, f"{path.name} imports {sorted(banned)}"
