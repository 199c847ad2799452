"""Errors a user can cause and fix: each prints as one line, without a traceback."""

import errno
import functools
import math
import re
import sys
from collections.abc import Callable, Sequence

#: How much of a value from a file an error line quotes (:func:`shown`).
SHOWN = 60


def shown(value: object, quote: bool = True) -> str:
    """``value`` as an error line quotes it: its ``repr`` (its text if not ``quote``),
    cut to :data:`SHOWN` characters with an ellipsis. A value may come from a file the
    user did not mean to share (``env=/etc/passwd``): a line never quotes more of it."""
    if isinstance(value, str):
        text = value
    elif not quote:
        text = str(value)
    else:  # a ListConfig shows as the list it holds; a repr's line breaks as spaces
        seq = isinstance(value, Sequence) and not isinstance(value, bytes | bytearray)
        text = " ".join(repr(list(value) if seq else value).split())
    cut = text if len(text) <= SHOWN else text[:SHOWN - 1] + "…"
    return repr(cut) if quote and isinstance(value, str) else cut


#: A value in single quotes: the quotes not inside a word (an apostrophe is: "scene's").
_QUOTED = re.compile(r"(?<!\w)'([^'\n]*)'(?!\w)")


def cut_quoted(text: str) -> str:
    """``text`` with every quoted value longer than :data:`SHOWN` cut (a library's
    message about a value, OmegaConf's ``Value '...' could not be converted``). Quotes
    pair from the left, as they were written."""
    return _QUOTED.sub(lambda m: shown(m.group(1)) if len(m.group(1)) > SHOWN
                       else m.group(0), text)


class UserError(Exception):
    """An error caused by input (config, file, name); the app prints it as one line."""


def one_line_errors(main: Callable[..., int]) -> Callable[..., int]:
    """A command line's ``main``: a :class:`UserError` prints as one line ``error: ...``
    on stderr and the exit status is 2."""

    @functools.wraps(main)
    def wrapped(*args, **kwargs) -> int:
        try:
            return main(*args, **kwargs)
        except UserError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2

    return wrapped


class ConfigError(UserError):
    """A config value is wrong.

    Args:
        key: Dotted config key, e.g. ``env.obstacles[2].vertices``.
        message: What is wrong and what would be right.
    """

    def __init__(self, key: str, message: str):
        # a key read from a file is file content too: each part is cut (see shown)
        key = ".".join(shown(part, quote=False) for part in str(key).split("."))
        message = cut_quoted(message)  # and so is a value it quotes
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")

    def __reduce__(self):
        # Raised in a worker process, it must unpickle in the parent (a process pool).
        return (type(self), (self.key, self.message))


class UnknownNameError(UserError):
    """A registry lookup for a name that is not registered."""


class PluginError(UserError):
    """A third-party plugin failed to import or register."""


class StoreError(UserError):
    """The run's tracking store cannot take its records (unusable, or failed mid-run).

    Args:
        uri: The store (``tracking.uri`` resolved).
        cause: What went wrong and, where it helps, what to do; one line.
    """

    def __init__(self, uri: str, cause: str):
        self.uri = uri
        self.cause = cause
        super().__init__(f"tracking store {uri}: {cause}")


def require(key: str, ok: bool, message: str) -> None:
    """Raise :class:`ConfigError` (``key``: ``message``) unless ``ok``."""
    if not ok:
        raise ConfigError(key, message)


def require_positive(key: str, value: object) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number above zero."""
    if not (isinstance(value, int | float) and value > 0 and math.isfinite(value)):
        raise ConfigError(key, f"must be a positive number; got {shown(value)}")


def os_line(e: OSError, what: str) -> str:
    """``what (No space left on device: 'path')``: an operating-system error on one line,
    with the file it was about and what a full disk or a file-size limit calls for."""
    if e.strerror:
        why = e.strerror + (f": {str(e.filename)!r}" if e.filename else "")
    else:  # raised by a library with its own message (pyarrow's names the file)
        why = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    hint = ("; free some space or write elsewhere"
            if e.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG) else "")
    return f"{what} ({why}){hint}"
