"""The layering the README promises, read from the source: the engine imports simpy,
shapely and numpy only (STYLE rule 1); neither the engine, the sensing nor the learners
import tracking, plotting or config machinery; tracking never imports the simulation or
the report; and no module or package imports one that imports it back."""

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


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _type_only(tree: ast.Module) -> set[int]:
    """Ids of the import nodes inside ``if TYPE_CHECKING:`` blocks (they run nothing)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            out |= {id(n) for b in node.body for n in ast.walk(b)}
    return out


def package_imports(path: Path) -> set[str]:
    """The modules of this package that ``path`` imports at run time (at the top or in
    a function body; ``from a import b`` counts ``a`` and, if it is a module, ``a.b``)."""
    tree = ast.parse(path.read_text(), str(path))
    skip = _type_only(tree)
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
    return {n for n in out if n in MODULES} - {module_name(path)}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def package_of(module: str) -> str:
    """``hcnm_lab.tracking.store`` -> ``hcnm_lab.tracking``; a top-level module is its own."""
    return ".".join(module.split(".")[:2])


def third_party(names: set[str]) -> set[str]:
    return {n for n in names if n.split(".")[0] not in STDLIB | {"hcnm_lab"}}


@pytest.mark.parametrize("path", sorted((PKG / "engine").glob("*.py")), ids=lambda p: p.name)
def test_engine_imports_simpy_shapely_numpy_numba_only(path):
    libs = {n.split(".")[0] for n in third_party(imported_roots(path))}
    # numba: the event engine's compiled behaviour kernel (engine/kernels.py)
    assert libs <= {"simpy", "shapely", "numpy", "numba"}, f"{path.name} imports {sorted(libs)}"
    inner = {n for n in imported_roots(path) if n.startswith("hcnm_lab")}
    # schema: the typed config dataclasses; compiled: the kernels' numba decorator, which
    # imports numba and the standard library only
    allowed = ("hcnm_lab.engine", "hcnm_lab.core.registry", "hcnm_lab.core.errors",
               "hcnm_lab.core.schema", "hcnm_lab.core.compiled")
    compiled = imported_roots(PKG / "core" / "compiled.py")
    assert {n.split(".")[0] for n in third_party(compiled)} == {"numba"}
    assert not {n for n in compiled if n.startswith("hcnm_lab")}
    outside = {n for n in inner if not n.startswith(allowed)}
    assert not outside, f"{path.name} reaches outside the engine: {sorted(outside)}"


@pytest.mark.parametrize(
    "path",
    sorted([*(PKG / "engine").glob("*.py"), *(PKG / "sensing").glob("*.py"),
            *(PKG / "learning").glob("*.py"), PKG / "runner.py"]),
    ids=lambda p: f"{p.parent.name}/{p.name}")
def test_simulation_never_imports_tracking_plotting_or_hydra(path):
    names = imported_roots(path)
    # the writer protocol the runner hands its records to imports the standard library
    # only (test_writer_protocol_imports_the_standard_library_only)
    banned = {n for n in names
              if n.split(".")[0] in {"mlflow", "matplotlib", "hydra", "omegaconf"}
              or (n.startswith(("hcnm_lab.tracking", "hcnm_lab.report"))
                  and n != "hcnm_lab.tracking.writer")}
    assert not banned, f"{path.name} imports {sorted(banned)}"


def test_writer_protocol_imports_the_standard_library_only():
    path = PKG / "tracking" / "writer.py"
    names = imported_roots(path)
    assert not third_party(names), sorted(third_party(names))
    assert not {n for n in names if n.startswith("hcnm_lab")}, sorted(names)


@pytest.mark.parametrize("path", sorted((PKG / "tracking").glob("*.py")),
                         ids=lambda p: p.name)
def test_tracking_never_sees_the_simulation_or_the_report(path):
    """Writers get plain data (records, a RunLayout, a state dict), never the engine's
    or the learner's objects; figures are a module of their own that report shares."""
    inner = package_imports(path)
    banned = {n for n in inner if n.startswith(
        ("hcnm_lab.engine", "hcnm_lab.learning", "hcnm_lab.sensing", "hcnm_lab.runner",
         "hcnm_lab.config.build", "hcnm_lab.report", "hcnm_lab.app"))}
    assert not banned, f"{path.name} imports {sorted(banned)}"


@pytest.mark.parametrize("path", sorted((PKG / "core").glob("*.py")), ids=lambda p: p.name)
def test_core_imports_nothing_of_the_lab_outside_core(path):
    """The model builds on core, so core reaching into any other part would make a circle."""
    outside = {n for n in package_imports(path) if not n.startswith("hcnm_lab.core")}
    assert not outside, f"core/{path.name} imports {sorted(outside)}"


@pytest.mark.parametrize("path", sorted((PKG / "figures").glob("*.py")), ids=lambda p: p.name)
def test_figures_draw_plain_data_and_import_only_core(path):
    """The drawing reads no store and runs no simulation: the report, the commands and
    the tracking hand it plain data, so it never imports them (nor they it back)."""
    outside = {n for n in package_imports(path)
               if not n.startswith(("hcnm_lab.core", "hcnm_lab.figures"))}
    assert not outside, f"figures/{path.name} imports {sorted(outside)}"


#: The top level's modules, by role: a newcomer finds every other module in a subpackage
#: named for its part (docs/layout.md).
TOP_LEVEL = {
    "the model's run (engine + sensing + learner) and its shortest paths": {"runner", "planning"},
    "commands, each python -m hcnm_lab.<name>": {
        "__main__", "app", "study", "draw", "render", "tune", "tune_workers", "bench"},
    "what other programs load: Gymnasium's env, pytest's plugin": {"gym", "testing"},
    "the package's summary": {"__init__"},
}


def test_the_top_level_holds_only_the_model_run_the_commands_and_the_adapters():
    on_disk = {p.stem for p in PKG.glob("*.py")}
    stated = set().union(*TOP_LEVEL.values())
    assert sorted(on_disk - stated) == [], "top-level modules of no stated role: move them " \
        "into the subpackage of their part, or state the role here and in docs/layout.md"
    assert sorted(stated - on_disk) == []


def test_no_module_imports_one_that_imports_it_back():
    graph = {m: package_imports(p) for m, p in MODULES.items()}
    assert cycles(graph) == []


def test_no_package_imports_one_that_imports_it_back():
    graph: dict[str, set[str]] = {}
    for m, p in MODULES.items():
        graph.setdefault(package_of(m), set()).update(
            package_of(d) for d in package_imports(p) if package_of(d) != package_of(m))
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


LAYOUT = PKG.parent / "docs" / "layout.md"


def layout_names(text: str) -> set[str]:
    """The modules docs/layout.md's tree names, as paths under ``hcnm_lab/``: a file at
    the package's indent (two spaces) is top-level, one at four spaces belongs to the
    subpackage named above it (``engine/``), and a subpackage's line names its
    ``__init__.py`` / ``__main__.py`` as ``engine/__init__.py``."""
    tree = text.split("```text\n", 1)[1].split("```", 1)[0]
    out, package = set(), None
    for line in tree.splitlines():
        words = [w.strip(";:,") for w in line.split()]
        indent = len(line) - len(line.lstrip())
        if not words:
            continue
        if indent == 2:  # a top-level module, a subpackage, or a heading
            package = words[0][:-1] if words[0].endswith("/") else None
            if package is None and words[0].endswith(".py"):
                out.add(words[0])
            elif package is not None:
                out |= {w for w in words[1:] if w.startswith(package + "/")
                        and w.endswith(".py")}
        elif indent == 4 and package is not None and words[0].endswith(".py"):
            out.add(f"{package}/{words[0]}")
    return out


def test_docs_layout_names_every_module_and_no_module_that_is_gone():
    on_disk = {p.relative_to(PKG).as_posix() for p in PKG.rglob("*.py")}
    named = layout_names(LAYOUT.read_text())
    assert sorted(on_disk - named) == [], "modules docs/layout.md does not name"
    assert sorted(named - on_disk) == [], "modules docs/layout.md names that do not exist"


def test_the_layout_reader_places_a_module_under_its_subpackage():
    text = ("```text\nhcnm_lab/\n  a.py   top\n  pkg/   pkg/__init__.py\n    b.py   in pkg\n"
            "                      b.py is only a description here\n  c.py   top\n```\n")
    assert layout_names(text) == {"a.py", "pkg/__init__.py", "pkg/b.py", "c.py"}
