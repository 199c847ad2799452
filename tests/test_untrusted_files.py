"""Every file a user hands the program is untrusted: each loading path (a scene by path and
by name, a config group file, ``init_from``, a run's stored files read back) goes through
:mod:`hcnm_lab.core.files`, which refuses a file past its bound in one line, in well under a
second, before anything is built from it, and never quotes more of a file than the value
at fault, cut to 60 characters."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import mlflow
import pytest
import yaml
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from hcnm_lab.config.composition import CONF_DIR, compose
from hcnm_lab.config.scene_file import load_scene
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core import files
from hcnm_lab.core.errors import SHOWN, ConfigError, UserError
from hcnm_lab.testing import within

ROOT = Path(__file__).resolve().parent.parent
#: What a hostile file holds where a value should be: it must never reach an error line
#: beyond SHOWN characters.
SECRET = "SECRET-" * 2000


# -- the files -----------------------------------------------------------------------------
def alias_bomb(levels: int = 9, fan: int = 10) -> str:
    """Each level a list of ``fan`` references to the level before: ``fan ** levels``
    nodes once expanded (a billion here), in 400 bytes."""
    lines = ["l0: &l0 [" + ", ".join(["x"] * fan) + "]"]
    lines += [f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * fan) + "]"
              for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


def block_nesting(depth: int) -> str:
    """Mappings nested ``depth`` levels by indentation."""
    return "".join(f"{'  ' * i}k{i}:\n" for i in range(depth)) + f"{'  ' * depth}v: 1\n"


def symlink_loop(p: Path) -> None:
    other = p.with_name(p.name + ".other")
    os.symlink(other, p)
    os.symlink(p, other)


def sparse(p: Path, size: int = 600 << 20) -> None:
    """A file of ``size`` bytes (600 MB) that takes no room on the disk."""
    with open(p, "wb") as f:
        f.truncate(size)


# (name, how the file is made, what the line says)
HOSTILE = [
    ("alias_bomb", lambda p: p.write_text(alias_bomb()),
     "expands to more than 100,000 nodes with its aliases (the bound on its size)"),
    ("alias_loop", lambda p: p.write_text("a: &a [1, *a]\n"),
     "an alias names a node that holds the alias (a loop)"),
    ("deep_blocks", lambda p: p.write_text(block_nesting(200)),
     "nests deeper than 64 levels (the bound on its nesting)"),
    ("deep_flow", lambda p: p.write_text("a: " + "[" * 100_000 + "]" * 100_000 + "\n"),
     "nests deeper than 64 levels (the bound on its nesting)"),
    ("sparse_600MB", sparse, "is 629,145,600 bytes; a {what} may have at most 1,048,576 "
                             "(the bound on its size)"),
    ("binary", lambda p: p.write_bytes(Path(sys.executable).resolve().read_bytes()[:4096]),
     "is a binary file (a NUL byte at offset"),
    ("not_utf8", lambda p: p.write_bytes("name: caf\xe9\n".encode("latin-1")),
     "is not UTF-8 text (invalid continuation byte: byte 0xe9 at offset 9)"),
    ("directory", lambda p: p.mkdir(), "is a directory, not a {what}"),
    ("symlink_loop", symlink_loop, "cannot be read (a symlink loop)"),
    ("fifo", os.mkfifo, "is a FIFO, not a {what}"),
    ("huge_integer", lambda p: p.write_text("a: " + "9" * 5000 + "\n"),
     "an integer out of range"),
]
IDS = [h[0] for h in HOSTILE]
HOSTILE_MAKERS = [(h[0], h[1]) for h in HOSTILE]


def refused(load, *args) -> tuple[str, float]:
    """The one line ``load(*args)`` is refused with, and the CPU seconds it took (this
    process's: the other worker's load does not count)."""
    t0 = time.process_time()
    with pytest.raises(UserError) as e:
        load(*args)
    return str(e.value), time.process_time() - t0


@pytest.mark.parametrize(("name", "make", "rule"), HOSTILE, ids=IDS)
def test_a_hostile_scene_file_is_refused_in_one_line_within_a_second(tmp_path, name, make,
                                                                     rule):
    path = tmp_path / "scene.yaml"
    make(path)
    line, cpu = refused(load_scene, str(path))
    assert line.startswith(f"env.file: {path}"), line  # the key, then the file
    assert rule.format(what="scene file") in line, line
    assert "\n" not in line and cpu < within(1.0), (line, cpu)


@pytest.fixture(scope="module")
def learner():
    from hcnm_lab.config.assemble import assemble

    return assemble(["learner=hcnm", "env=static"], path_ratio=False)[1].learner


#: What a learner state (JSON, read by load_json) is refused for, where not as a scene.
AS_JSON = {"sparse_600MB": "is 629,145,600 bytes; a learner state may have at most "
                           "67,108,864 (the bound on its size)",
           "deep_flow": "is not JSON (Expecting value at line 1, column 1), not a learner state",
           "deep_json": "nests deeper than 64 levels (the bound on its nesting)"}
JSON_CASES = [h for h in HOSTILE if h[0] in ("sparse_600MB", "binary", "not_utf8",
                                             "directory", "symlink_loop", "fifo")]
JSON_CASES += [("deep_json", lambda p: p.write_text("[" * 100_000 + "]" * 100_000), ""),
               ("deep_but_parsed", lambda p: p.write_text("[" * 100 + "]" * 100), "")]
AS_JSON["deep_but_parsed"] = AS_JSON["deep_json"]


@pytest.mark.parametrize(("name", "make", "rule"), JSON_CASES, ids=[c[0] for c in JSON_CASES])
def test_a_hostile_learner_state_is_refused_in_one_line_within_a_second(
        tmp_path, learner, name, make, rule):
    path = tmp_path / "state.json"
    make(path)
    line, cpu = refused(learner.load, path)
    assert line.startswith(f"learner.init_from: {path}: "), line
    assert AS_JSON.get(name, rule).format(what="learner state") in line, line
    assert "\n" not in line and cpu < within(1.0), (line, cpu)


#: What a config group file is refused for, as the app's one line says it.
BY_NAME = {
    "alias_bomb": "hostile.yaml:5:5: expands to more than 100,000 nodes with its aliases",
    "alias_loop": "hostile.yaml:1:11: an alias names a node that holds the alias (a loop)",
    "deep_blocks": "hostile.yaml:65:129: nests deeper than 64 levels",
    "deep_flow": "hostile.yaml:1:1003: nests deeper than 64 levels",
    "sparse_600MB": "hostile.yaml: is more than 1,048,576 bytes; a YAML file may have at most "
                    "1,048,576 (the bound on its size)",
    "huge_integer": "hostile.yaml:1:4: YAML syntax error: an integer out of range",
}


@pytest.mark.parametrize("name", list(BY_NAME))
def test_a_hostile_config_group_file_is_refused_by_name(tmp_path, name):
    """``env=<name>`` with the file on Hydra's search path: Hydra reads it through
    OmegaConf, whose loader is the bounded one once the app has started; the app's line
    is the one a user sees."""
    from hcnm_lab.core.foreign_errors import hydra_line

    conf = tmp_path / "conf"
    (conf / "env").mkdir(parents=True)
    dict(HOSTILE_MAKERS)[name](conf / "env" / "hostile.yaml")
    t0 = time.process_time()
    with pytest.raises(Exception) as e:  # noqa: B017, PT011 (Hydra's own, or ours)
        compose(["env=hostile", f"hydra.searchpath=[file://{conf}]"])
    cpu = time.process_time() - t0
    line = hydra_line(e.value, CONF_DIR, lambda: compose([]))
    assert line is not None and line.startswith(str(conf / "env")), (type(e.value), line)
    assert BY_NAME[name] in line, line
    assert cpu < within(1.0), cpu


def test_every_shipped_config_file_reads_as_omegaconf_reads_it():
    """The bounded loader keeps OmegaConf's reading (its floats, no timestamps) on every
    config file the project and its plugins ship, and on the forms it changes."""
    from omegaconf import _utils

    files.bound_omegaconf_loads()
    plain = _utils._hcnm_lab_unbounded()
    paths = sorted(Path(CONF_DIR).rglob("*.yaml")) + sorted(ROOT.glob("plugins/*/src/*/conf/**/*.yaml"))
    assert len(paths) > 40
    for p in paths:
        text = p.read_text()
        assert files.parse_yaml(text, str(p), "conf") == yaml.load(text, Loader=plain), p
    forms = "a: 1e3\nb: 2020-01-01\nc: .5\nd: &d {x: [1, 2]}\ne: *d\nf: {<<: *d, y: 2}\ng: 0x1f\n"
    assert files.parse_yaml(forms, "forms", "k") == yaml.load(forms, Loader=plain)
    assert files.parse_yaml(forms, "forms", "k")["a"] == 1000.0  # YAML 1.1 alone: a string
    # a run's stored config and params are read as yaml.dump wrote them: YAML 1.1
    assert files.parse_yaml(forms, "forms", "k", plain=True) == yaml.safe_load(forms)
    assert files.parse_yaml(forms, "forms", "k", plain=True)["a"] == "1e3"
    with pytest.raises(UserError, match="found duplicate key a"):
        files.parse_yaml("a: 1\na: 2\n", "dup", "k")
    with pytest.raises(UserError, match="could not determine a constructor"):
        files.parse_yaml("a: !!python/object/apply:os.system [echo hi]\n", "tag", "k")


def test_the_nesting_bound_holds_at_its_edge():
    bound = files.Bound(bytes=1 << 20, depth=3)
    assert files.parse_yaml("a: {b: [1]}", "t", "k", bound) == {"a": {"b": [1]}}
    with pytest.raises(UserError, match="nests deeper than 3 levels"):
        files.parse_yaml("a: {b: [[1]]}", "t", "k", bound)


def test_the_node_bound_counts_an_alias_as_the_node_it_names():
    """A list of 13 (14 nodes), its alias (14 more), the root list and one more item: 30.
    Counted without expanding the alias it would be 17."""
    bound = files.Bound(bytes=1 << 20, nodes=30)
    items = ", ".join(str(i) for i in range(13))
    assert files.parse_yaml(f"[&a [{items}], *a, 0]", "t", "k", bound)[1] == list(range(13))
    with pytest.raises(UserError, match="expands to more than 30 nodes"):
        files.parse_yaml(f"[&a [{items}], *a, 0, 0]", "t", "k", bound)


def test_a_param_that_is_an_alias_bomb_stays_a_string():
    """A stored run's params are read back as YAML (``report``, ``draw``): a store handed
    on is no more trusted than a scene file."""
    from hcnm_lab.report.runs import _parse

    bomb = alias_bomb(levels=8).replace("\n", ", ").rstrip(", ")
    bomb = "{" + bomb + "}"
    t0 = time.process_time()
    assert _parse(bomb) == bomb
    assert time.process_time() - t0 < within(1.0)


# -- nothing of a file in an error line beyond the value at fault -----------------------------
def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    else:
        yield path


def _set(node, path, value):
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _leaked(line: str) -> bool:
    """Whether ``line`` holds more than SHOWN characters of SECRET in one piece."""
    return any(len(m) > SHOWN for m in re.findall(r"(?:SECRET-|ECRET-|CRET-|RET-|ET-|T-|-)?"
                                                    r"(?:SECRET-)+S?E?C?R?E?T?", line))


def test_no_error_quotes_more_of_a_scene_file_than_the_value_cut_short(tmp_path):
    """A long string at each value of a shipped scene in turn, and as a key: every error
    the scene's check raises quotes at most SHOWN characters of it."""
    scene = OmegaConf.to_container(OmegaConf.load(Path(CONF_DIR) / "env" / "mixed.yaml"))
    cfg = compose(["tracking=none", "env=mixed"])
    cases = [(p, SECRET) for p in _leaves(scene) if p != ("name",)]
    cases.append((("obstacles", 0, SECRET), 1.0))  # a key
    cases.append(((SECRET,), 1.0))
    raised = 0
    for path, value in cases:
        bad = OmegaConf.to_container(OmegaConf.load(Path(CONF_DIR) / "env" / "mixed.yaml"))
        _set(bad, path, value)
        f = tmp_path / "mixed.yaml"
        f.write_text(yaml.safe_dump(bad))
        c = cfg.copy()
        c.env = {"file": str(f)}
        try:
            settings_from(c)
        except UserError as e:
            raised += 1
            assert not _leaked(str(e)), (path, str(e)[:300])
    assert raised > len(cases) // 2  # most of them are errors: the check was exercised
    line, _ = refused(load_scene, "/etc/passwd")
    assert line.startswith("env.file: /etc/passwd: ") and "root:" not in line, line


def test_shown_and_the_key_of_a_config_error_cut_file_content():
    from hcnm_lab.core.errors import cut_quoted, shown

    assert shown("x" * 100) == repr("x" * (SHOWN - 1) + "…")
    assert shown("short") == "'short'"
    assert len(shown(list(range(100)))) == SHOWN
    assert cut_quoted(f"Value '{'v' * 100}' of 'type'") == \
        f"Value '{'v' * (SHOWN - 1)}…' of 'type'"
    hydras = ("unknown option 'broken' of config group 'hydra/sweeper'; options: basic, "
              "covering; perhaps it is the Hydra plugin that failed to import: x.y "
              "(ModuleNotFoundError: No module named 'no_such_module_for_this_test')")
    assert cut_quoted(hydras) == hydras  # quotes pair from the left; none is long
    assert cut_quoted(f"the scene's key '{'v' * 100}' isn't") == \
        f"the scene's key '{'v' * (SHOWN - 1)}…' isn't"  # apostrophes are no quotes
    e = ConfigError("env." + "k" * 100, f"unknown key {'v' * 100!r}")
    assert e.key == "env." + "k" * (SHOWN - 1) + "…"
    assert "v" * SHOWN not in str(e)


# -- the command line ------------------------------------------------------------------------
@pytest.mark.slow
def test_hostile_files_on_the_command_line_are_one_line_exit_2_nothing_stored(tmp_path):
    """As a user types them: one line, exit 2, no run stored, no helper left running."""
    conf = tmp_path / "conf"
    (conf / "env").mkdir(parents=True)
    (conf / "env" / "bomb.yaml").write_text(alias_bomb())
    (tmp_path / "bomb.yaml").write_text(alias_bomb())
    secret = tmp_path / "passwd"
    secret.write_text("\n".join(f"user{i}:x:{i}:{i}:{SECRET[:200]}:/home:/bin/sh"
                                for i in range(40)))
    symlink_loop(tmp_path / "loop.yaml")
    sparse(tmp_path / "state.json")
    db = tmp_path / "mlflow.db"
    cases = {
        "bomb_by_path": (["env=bomb.yaml"], "env.file: bomb.yaml:5:5: expands to more than"),
        "bomb_by_name": (["env=bomb", f"hydra.searchpath=[file://{conf}]"],
                         f"env=bomb: {conf}/env/bomb.yaml:5:5: expands to more than "
                         "100,000 nodes"),
        "passwd": ([f"env={secret}"], f"env.file: {secret}: "),
        "loop": (["env=loop.yaml"], "env.file: loop.yaml: cannot be read (a symlink loop)"),
        "state": ([f"learner.init_from={tmp_path / 'state.json'}"],
                  "learner.init_from: "),
    }
    procs = {name: subprocess.Popen(
        [sys.executable, "-m", "hcnm_lab", *args, "max_rounds=1",
         f"tracking.uri=sqlite:///{db}", "hydra.run.dir=out"],
        cwd=tmp_path, env={**os.environ, "HYDRA_FULL_ERROR": "0"}, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE) for name, (args, _) in cases.items()}
    for name, p in procs.items():
        _, err = p.communicate(timeout=120)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert p.returncode == 2 and len(lines) == 1, (name, p.returncode, err[-2000:])
        assert lines[0].startswith("error: " + cases[name][1]), (name, lines[0])
        assert not _leaked(lines[0]) and len(lines[0]) < 400, (name, lines[0])
    if db.exists():
        mlflow.set_tracking_uri(f"sqlite:///{db}")
        assert MlflowClient().search_runs(["0", "1"]) == []
    helpers = [p for p in Path("/proc").glob("[0-9]*")
               if _cwd_in(p, tmp_path) and b"hcnm_lab" in _cmdline(p)]
    assert helpers == []


def _cmdline(p: Path) -> bytes:
    try:
        return (p / "cmdline").read_bytes()
    except OSError:
        return b""


def _cwd_in(p: Path, d: Path) -> bool:
    try:
        return Path(os.readlink(p / "cwd")).is_relative_to(d)
    except OSError:
        return False


def test_a_stored_trajectory_is_bounded_by_its_metadata_before_it_is_read(tmp_path):
    """A Parquet file of 12 million rows in a few kilobytes (its column compresses to
    nothing) is refused from its footer; a file that is not Parquet in one line."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    bomb = tmp_path / "round_1.parquet"
    pq.write_table(pa.table({"x": pa.nulls(12_000_000, pa.float64())}), bomb)
    assert bomb.stat().st_size < 100_000
    line, cpu = refused(files.read_parquet, bomb, "run r1")
    assert line == (f"run r1: {bomb}: has 12,000,000 rows; a trajectory file may have at "
                    "most 10,000,000 (the bound on its rows)")
    assert cpu < within(1.0), cpu
    (tmp_path / "text.parquet").write_text("x,y\n1,2\n")
    line, _ = refused(files.read_parquet, tmp_path / "text.parquet", "run r1")
    assert line.startswith(f"run r1: {tmp_path / 'text.parquet'}: is not a Parquet file ("), line
    small = tmp_path / "round_2.parquet"
    pq.write_table(pa.table({"x": [1.0, 2.0]}), small)
    assert files.read_parquet(small, "run r1")["x"].tolist() == [1.0, 2.0]
