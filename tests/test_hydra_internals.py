"""Hydra's private API, used in one place (hcnm_lab/core/hydra_internals.py): a Hydra whose
internals changed fails here, by name, before a composition goes wrong; no other module
imports them."""

from __future__ import annotations

import ast
from pathlib import Path

from hcnm_lab.core import hydra_internals
from hcnm_lab.core.hydra_internals import changes

ROOT = Path(__file__).resolve().parent.parent


def test_the_internals_the_project_uses_are_as_written():
    assert changes() == []


def test_a_changed_internal_is_named(monkeypatch):
    """A deliberate change: a parameter renamed, a method gone, a field added."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl

    def load_sweep_config(self, master_config, overrides):  # Hydra renamed a parameter
        raise AssertionError

    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config", load_sweep_config)
    monkeypatch.delattr(hydra_internals.basic_sweeper()[0], "split_arguments")
    got = changes()
    assert len(got) == 2, got
    assert "ConfigLoaderImpl.load_sweep_config takes ('self', 'master_config', 'overrides')" \
        in got[0] and got[0].startswith("Hydra 1.3")
    assert got[1].endswith("BasicSweeper.split_arguments is gone")


def test_the_basic_launchers_target_is_what_hydra_configures():
    from hydra import compose, initialize_config_dir

    from hcnm_lab.config.composition import CONF_DIR

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["hydra/launcher=basic"], return_hydra_config=True)
    assert cfg.hydra.launcher._target_ == hydra_internals.BASIC_LAUNCHER


def test_nothing_else_imports_hydras_internals():
    """Every Python file of the project (the package, its Hydra plugins, the plugins'
    sources): only hydra_internals.py imports ``hydra._internal`` or
    ``hydra.core.singleton``."""
    files = [*(ROOT / "hcnm_lab").rglob("*.py"), *(ROOT / "hydra_plugins").rglob("*.py"),
             *(ROOT / "plugins").glob("*/src/**/*.py")]
    assert len(files) > 50
    found = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n.startswith(("hydra._internal", "hydra.core.singleton")) for n in names):
                found.append(path.relative_to(ROOT).as_posix())
    assert set(found) == {"hcnm_lab/core/hydra_internals.py"}, found
