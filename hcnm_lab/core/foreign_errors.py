"""One line for each error another library raises at a user's input: Hydra's (an unknown
option or key, an override its grammar rejects, a config file it cannot read), OmegaConf's
(an interpolation that cannot be resolved), YAML's, the OS's (a place that cannot take
files) and joblib's (a sweep's worker that died). The app (:func:`hcnm_lab.app.main`)
prints them, with exit status 2; the package's own one-line errors are in
:mod:`hcnm_lab.core.errors`.
"""

from __future__ import annotations

import contextlib
import difflib
import errno
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf
from omegaconf.errors import (
    GrammarParseError,
    InterpolationResolutionError,
    MissingMandatoryValue,
    OmegaConfBaseException,
)

from hcnm_lab.core.errors import UserError, shown

#: OmegaConf errors a config value causes (an interpolation that cannot be resolved, a
#: mandatory ``???`` left unset), as opposed to a bug in the code that reads the config.
CONFIG_VALUE_ERRORS = (InterpolationResolutionError, GrammarParseError, MissingMandatoryValue)


def omegaconf_line(e: OmegaConfBaseException) -> str:
    """An OmegaConf error as ``key: message`` on one line."""
    key = getattr(e, "full_key", None)
    msg = (str(getattr(e, "msg", None) or e).strip().splitlines() or [type(e).__name__])[0]
    return f"{key}: {msg}" if key else msg


def os_error_line(e: BaseException) -> str | None:
    """One line for a file that could not be written (Hydra's ``.hydra/`` files in the
    output folder, say) because the disk is full or the place cannot take files, or
    None."""
    if not isinstance(e, OSError) or e.errno not in _PLACE_ERRNOS:
        return None
    from hcnm_lab.core.errors import os_line

    return os_line(e, "a file could not be written")


#: OS errors that say the place cannot take files, not that the input is wrong.
_PLACE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES,
                 errno.EPERM, errno.EEXIST, errno.ENOTDIR, errno.EISDIR)


def worker_death_line(e: BaseException) -> str | None:
    """One line for a sweep that stopped because the joblib launcher lost a worker
    process (killed by hand, by a scheduler, or by the kernel for memory), or None. The
    sweep's parent run then ends the runs left RUNNING as KILLED and says how many jobs
    finished (:meth:`hcnm_lab.tracking.sweep.SweepCallback._abandon`)."""
    try:
        from joblib.externals.loky.process_executor import TerminatedWorkerError
    except ImportError:
        return None
    if not isinstance(e, TerminatedWorkerError):
        return None
    codes = re.search(r"exit codes of the workers are (\{[^}]*\})", str(e))
    how = f" (exit codes {codes.group(1)})" if codes else ""
    return (f"a worker process of the sweep died{how}, so the launcher stopped the sweep; "
            "the jobs that finished are stored")


def hydra_line(e: BaseException, conf_dir: str, composed: Callable[[], Any]) -> str | None:
    """One line for an error Hydra raised while reading the command line or the config
    files, or None for any other error (raised as it is).

    Args:
        e: The error.
        conf_dir: The app's config folder (a file in it is named as ``group=option``).
        composed: The app's config composed with no overrides (the keys a misspelt
            override is matched against); called only for such an override.
    """
    from hcnm_lab.core.files import FileRefused

    if isinstance(e, FileRefused) and not e.key:  # a config file, refused by its size
        return f"{_choice_of(e.name, conf_dir)}{e}"
    if isinstance(e, UserError):
        return str(e)
    line = _config_text_line(e, conf_dir)
    return line if line is not None else _hydra_error_line(e, composed)


def _config_text_line(e: BaseException, conf_dir: str) -> str | None:
    """One line for a config file whose text cannot be read: YAML past a bound or that
    does not parse, or bytes that are not UTF-8; else None."""
    import yaml

    from hcnm_lab.core.files import is_bound, yaml_problem

    if is_bound(e):
        mark = e.problem_mark
        return (f"{_choice_of(mark.name, conf_dir)}{mark.name}:{mark.line + 1}:{mark.column + 1}: "
                f"{yaml_problem(e)}")
    if isinstance(e, yaml.MarkedYAMLError):
        return _syntax_line(e)
    if isinstance(e, yaml.YAMLError):
        return f"YAML error in a config file: {_joined(str(e))}"
    if isinstance(e, UnicodeDecodeError) and (name := _file_in(e)):
        return f"{name}: not UTF-8 text ({e.reason}: byte {e.object[e.start]:#x} at {e.start})"
    return None


def _syntax_line(e: Any) -> str:
    """A YAML syntax error as ``file:line:column: YAML syntax error: ...``, with where
    its context began."""
    mark, ctx = e.problem_mark or e.context_mark, e.context_mark
    where = f"{mark.name}:{mark.line + 1}:{mark.column + 1}" if mark else "a config file"
    since = (f" ({e.context} at line {ctx.line + 1}, column {ctx.column + 1})"
             if e.context and ctx else "")
    return f"{where}: YAML syntax error: {shown(e.problem or e.context, quote=False)}{since}"


def _hydra_error_line(e: BaseException, composed: Callable[[], Any]) -> str | None:
    """One line for an error of Hydra's own: an override its grammar rejects, an unknown
    option of a config group, a key the config does not have; else None."""
    from hydra.errors import (
        ConfigCompositionException,
        HydraException,
        MissingConfigException,
        OverrideParseException,
    )

    if isinstance(e, OverrideParseException):
        return _parse_line(e.override, e.message)
    if isinstance(e, MissingConfigException) and e.options and e.missing_cfg_file:
        return _unknown_option_line(e)
    if isinstance(e, ConfigCompositionException) and isinstance(e.__cause__,
                                                                 OmegaConfBaseException):
        return _override_line(e, composed)
    if isinstance(e, HydraException):
        text = str(e).split("\nConfig search path:")[0].split("\nSee https://hydra.cc")[0]
        return _joined(text)
    return None


def _unknown_option_line(e: Any) -> str:
    """``group=name`` names no option of the group: say so, with a close match, the
    options, and the Hydra plugin that failed to import if the group is Hydra's."""
    group, _, name = str(e.missing_cfg_file).rpartition("/")
    close = difflib.get_close_matches(name, e.options, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    broken = _broken_hydra_plugin() if group.startswith("hydra/") else None
    cause = f"; perhaps it is the Hydra plugin that failed to import: {broken}" \
        if broken else ""
    return (f"{group}={name}: unknown option {name!r} of config group {group!r}{hint}; "
            f"options: {', '.join(e.options)}{cause}")


def _choice_of(path: str, conf_dir: str) -> str:
    """``group=option: `` for a config group file (``env=hostile: `` for
    ``<conf>/env/hostile.yaml``) under the app's config folder or a ``file://`` folder of
    ``hydra.searchpath`` on the command line, else "" (the file's path says the rest)."""
    roots = [Path(conf_dir)]
    for arg in sys.argv[1:]:
        if arg.lstrip("+").startswith("hydra.searchpath="):
            roots += [Path(m) for m in re.findall(r"file://([^,\]'\"]+)", arg)]
    for root in roots:
        with contextlib.suppress(ValueError):
            rel = Path(path).resolve().relative_to(root.resolve())
            if len(rel.parts) > 1:
                return f"{rel.parent.as_posix()}={rel.stem}: "
    return ""


def _broken_hydra_plugin() -> str | None:
    """The first module under the ``hydra_plugins`` namespace that does not import, with
    why (``hydra_plugins.x.y (ModuleNotFoundError: No module named 'z')``), else None.
    Hydra skips such a module with a warning, so the options it would have registered
    (a sweeper, a launcher) are missing and the error names only the option."""
    import importlib
    import pkgutil

    try:
        import hydra_plugins
    except ImportError:
        return None
    for mod in pkgutil.walk_packages(hydra_plugins.__path__, "hydra_plugins.",
                                     onerror=lambda _name: None):
        try:
            importlib.import_module(mod.name)
        except Exception as err:  # noqa: BLE001 (any failure is what is reported)
            return f"{mod.name} ({type(err).__name__}: {err})"
    return None


def _file_in(e: BaseException) -> str | None:
    """The name of the innermost text file open in the frames ``e`` went through (the
    config file Hydra was reading: its decoding error does not name it)."""
    import io

    name, tb = None, e.__traceback__
    while tb is not None:
        for v in tb.tb_frame.f_locals.values():
            if isinstance(v, io.TextIOBase) and isinstance(getattr(v, "name", None), str):
                name = v.name
        tb = tb.tb_next
    return name


def _joined(text: str) -> str:
    return "; ".join(ln.strip().rstrip(".") for ln in text.strip().splitlines() if ln.strip())


def _parse_line(override: str, message: str) -> str:
    """An override Hydra's grammar rejects; non-ASCII text gets how to quote it."""
    key, eq, value = override.partition("=")
    odd = [c for c in override if not c.isascii()]
    if odd and not key.isascii():
        return f"{override}: config keys are ASCII only ({odd[0]!r} in {key!r})"
    if odd and eq:
        return (f"{override}: Hydra reads {odd[0]!r} only inside quotes; quote the value, "
                f"as {key}='{value}' (in a shell: \"{key}='{value}'\")")
    first = (message.strip().splitlines() or ["cannot parse it"])[0]
    return (f"{override}: {first} (override grammar: "
            "https://hydra.cc/docs/advanced/override_grammar/basic)")


def _override_line(e: BaseException, composed: Callable[[], Any]) -> str:
    """``foo=1`` for a key the config does not have: say so, with a close match."""
    cause = e.__cause__
    key = str(getattr(cause, "full_key", "") or "")
    if not key or "not in struct" not in str(cause):
        return _joined(str(e))
    parent, _, leaf = key.rpartition(".")
    known: list[str] = []
    with contextlib.suppress(Exception):  # the hint is a nicety: never fail over it
        node = OmegaConf.select(composed(), parent) if parent else composed()
        known = [str(k) for k in node]
    if leaf in known:  # the config has it: an earlier override replaced its parent
        return f"{key}: cannot be set: an earlier override replaced {parent!r}"
    close = difflib.get_close_matches(leaf, known, n=1)
    hint = f" (did you mean {'.'.join(filter(None, (parent, close[0])))!r}?)" if close else ""
    return f"{key}: no such key in the config{hint}; to add one, write +{key}=..."
