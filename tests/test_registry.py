"""Registries and the plugin loader."""

import pytest

from hcnm_lab.core.errors import PluginError, UnknownNameError
from hcnm_lab.core.registry import Registry


def test_register_get_and_names():
    r = Registry("widget")
    r.register("alpha", object)

    @r.register("beta")
    class Beta:
        """A beta widget."""

    assert r.names() == ["alpha", "beta"]
    assert r.get("beta").obj is Beta
    assert r.get("beta").doc == "A beta widget."
    assert "alpha" in r


def test_duplicate_names_raise():
    r = Registry("widget")
    r.register("alpha", object)
    with pytest.raises(ValueError, match="already registered"):
        r.register("alpha", int)


def test_unknown_name_lists_known_names_and_a_close_match():
    r = Registry("learner")
    for n in ("hcnm", "cnm", "hrlm"):
        r.register(n, object)
    with pytest.raises(UnknownNameError) as e:
        r.get("hcmn")
    msg = str(e.value)
    assert "unknown learner 'hcmn'" in msg and "did you mean 'hcnm'" in msg
    assert "known: cnm, hcnm, hrlm" in msg
    assert "did you mean" not in r.unknown_message("zzzz")


def test_plugin_import_error_stops_with_the_plugin_name(monkeypatch):
    import hcnm_lab.config.plugins as plugins

    class EP:
        name = "broken"
        value = "no_such_module_xyz:register"
        dist = None

        def load(self):
            import no_such_module_xyz  # noqa: F401

    monkeypatch.setattr(plugins, "entry_points", lambda group: [EP()])
    monkeypatch.setattr(plugins, "_loaded", {})
    monkeypatch.setattr(plugins, "_scanned", False)
    with pytest.raises(PluginError, match="plugin 'broken'.*ModuleNotFoundError"):
        plugins.load_plugins()


def test_plugins_are_loaded_once_and_a_failed_load_is_tried_again(monkeypatch):
    import hcnm_lab.config.plugins as plugins

    scans = []

    class EP:
        name = "flaky"
        value = "flaky:register"
        dist = None

        def load(self):
            if len(scans) == 1:
                raise ImportError("not yet")
            return lambda: None

    def entry_points(group):
        scans.append(group)
        return [EP()]

    monkeypatch.setattr(plugins, "entry_points", entry_points)
    monkeypatch.setattr(plugins, "_loaded", {})
    monkeypatch.setattr(plugins, "_scanned", False)
    with pytest.raises(PluginError, match="plugin 'flaky'"):
        plugins.load_plugins()
    assert "flaky" in plugins.load_plugins()  # the failure was not remembered as done
    plugins.load_plugins()
    assert len(scans) == 2  # and once loaded, the metadata is not read again


def test_plugin_that_registers_is_recorded_with_its_source(monkeypatch):
    import hcnm_lab.config.plugins as plugins
    from hcnm_lab.core.registry import LEARNERS

    class EP:
        name = "demo"
        value = "demo:register"
        dist = None

        def load(self):
            def register():
                LEARNERS.register("demo_learner", object)

            return register

    monkeypatch.setattr(plugins, "entry_points", lambda group: [EP()])
    monkeypatch.setattr(plugins, "_loaded", {})
    monkeypatch.setattr(plugins, "_scanned", False)
    try:
        added = plugins.load_plugins()
        assert added["demo"] == {"learner": ["demo_learner"]}
        assert LEARNERS.get("demo_learner").source == "demo"
    finally:
        LEARNERS.unregister("demo_learner")
