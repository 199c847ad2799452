"""Third-party plugins: packages with an entry point in group ``hcnm_lab.plugins``.

Each is imported at start-up and registers itself in the registries. An import error
stops the run with the plugin's name; it is never swallowed.
"""

from __future__ import annotations

from importlib.metadata import entry_points

from hcnm_lab.core.errors import PluginError
from hcnm_lab.core.registry import ALL, Registry

GROUP = "hcnm_lab.plugins"
_loaded: dict[str, dict[str, list[str]]] = {}
#: Every entry point of the group is loaded (reading the installed distributions' metadata
#: takes about 16 ms, and a sweep worker builds one run after another).
_scanned = False


def load_builtins() -> None:
    """Import the modules whose import registers the built-in entries."""
    import hcnm_lab.engine.robots  # noqa: F401
    import hcnm_lab.engine.scenarios  # noqa: F401
    import hcnm_lab.learning.hcnm  # noqa: F401
    import hcnm_lab.learning.hrlm  # noqa: F401
    import hcnm_lab.sensing.states  # noqa: F401
    import hcnm_lab.tracking.console  # noqa: F401
    import hcnm_lab.tracking.mlflow_writer  # noqa: F401


def load_plugins() -> dict[str, dict[str, list[str]]]:
    """Load built-ins and every installed plugin once; returns what each plugin added.

    Raises:
        PluginError: A plugin failed to import or register (its name in the message).
    """
    global _scanned
    load_builtins()
    if _scanned:
        return dict(_loaded)
    for ep in entry_points(group=GROUP):
        if ep.name in _loaded:
            continue
        before = {k: set(r.names()) for k, r in ALL.items()}
        dist = ep.dist.name if ep.dist else ep.name
        Registry.current_source = dist
        try:
            obj = ep.load()
            if callable(obj):
                obj()
        except Exception as e:  # re-raised with the plugin's name: never swallowed
            raise PluginError(
                f"plugin {ep.name!r} ({dist}, {ep.value}) failed to load: "
                f"{type(e).__name__}: {e}"
            ) from e
        finally:
            Registry.current_source = "hcnm_lab"
        _loaded[ep.name] = {k: sorted(set(r.names()) - before[k]) for k, r in ALL.items()
                            if set(r.names()) - before[k]}
    _scanned = True
    return dict(_loaded)


def describe() -> str:
    """The plugins loaded and every registry's names with their sources."""
    plugins = load_plugins()
    lines = ["Plugins (entry point group hcnm_lab.plugins):"]
    if not plugins:
        lines.append("  (none installed)")
    for name, added in plugins.items():
        what = "; ".join(f"{k}: {', '.join(v)}" for k, v in added.items()) or "nothing"
        lines.append(f"  {name}: {what}")
    lines.append("")
    lines.append("Registered names:")
    for kind, reg in ALL.items():
        items = ", ".join(f"{e.name}" + ("" if e.source == "hcnm_lab" else f" [{e.source}]")
                          for e in reg)
        lines.append(f"  {kind}: {items or '(none)'}")
    return "\n".join(lines)
