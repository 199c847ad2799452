"""Files the program writes and files it reads.

Written whole or not at all (:func:`write_whole`): what a full disk or a kill stops
half-way leaves the file that was there as it was, never a part of the new one.

Read within bounds (:func:`read_text`, :func:`load_yaml`, :func:`parse_yaml`,
:func:`load_json`): every file a user hands the program (a scene, a config group file,
a learner state for ``init_from``, a run's stored config that ``report``, ``draw`` and
``render`` read back) is untrusted until it has passed the same checks: a regular file
(not a directory, a FIFO or a device; a symlink loop is refused by the operating
system), at most :class:`Bound` ``.bytes`` long, UTF-8 text without NUL bytes, nested
at most ``.depth`` levels, and at most ``.nodes`` nodes once its YAML aliases are
expanded (nine levels of ten references to the level before would be a billion). A
file past a bound is refused in one line naming the file, the key it was given for and
the bound, before anything is built from it; the line quotes no more of the file than
the value at fault, cut to :data:`hcnm_lab.core.errors.SHOWN` characters.
:func:`bound_omegaconf_loads` puts the same YAML loader under every ``OmegaConf.load``
in the process, which is how Hydra reads the config group files. ``SECURITY.md`` says
what the program trusts and what it does not.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.events import AliasEvent, ScalarEvent
from yaml.nodes import MappingNode, SequenceNode
from yaml.resolver import Resolver

from hcnm_lab.core.errors import ConfigError, shown


def write_whole(path: Path, write: Callable[[Path], object]) -> None:
    """Have ``write`` make the file at a temporary path beside ``path``, then put it in
    ``path``'s place in one rename (on one disk: it needs no room). If ``write`` or the
    rename fails, the temporary file is removed and the error raised."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()  # gone after the rename; a part of one if write failed


# -- reading ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Bound:
    """What one file may cost to read.

    Attributes:
        bytes: Its size.
        depth: How deep mappings and lists may nest in it.
        nodes: Its nodes (every mapping, list, key and value) with every YAML alias
            expanded where it is used, as anything built from the file will hold them.
    """

    bytes: int
    depth: int = 64
    nodes: int = 100_000


#: A YAML file: a scene, a config group file, a run's stored config. The largest
#: scene shipped is 1.3 kB and 150 nodes, a run's stored config 4.5 kB.
YAML_BOUND = Bound(bytes=1 << 20)
#: A JSON file the program wrote: a learner state (about 0.5 MB after a run), a job's
#: record. JSON has no aliases: its nodes are bounded by its size.
JSON_BOUND = Bound(bytes=64 << 20, nodes=10_000_000)


class FileRefused(ConfigError):
    """A file the program will not read: missing, not a regular file, past a
    :class:`Bound`, or not text of its kind: ``key: file: rule`` (``file: rule`` where
    the reader does not know the key the file was given for)."""

    def __init__(self, key: str, name: str, rule: str):
        self.name, self.rule = name, rule
        super().__init__(key, f"{name}: {rule}")
        if not key:
            self.args = (f"{name}: {rule}",)

    def __reduce__(self):
        return (type(self), (self.key, self.name, self.rule))


class BoundExceeded(yaml.MarkedYAMLError):
    """A YAML document past its :class:`Bound`, raised while it is composed (before
    anything is built from it), at the node where the bound was passed."""

    def __init__(self, rule: str, mark: Any):
        super().__init__(problem=rule, problem_mark=mark)


def read_text(path: str | Path, key: str, what: str = "file",
              bound: Bound = YAML_BOUND, name: str | None = None) -> str:
    """The text of the file at ``path``, if it is a regular file within ``bound.bytes``,
    UTF-8 and free of NUL bytes.

    Args:
        path: The file (``~`` expanded; a relative path starts at the working folder).
        key: The config key or option the file was given for, for the error.
        what: What the file should be (``scene file``), for the error.
        bound: Its bound (only ``bytes`` is used here).
        name: What the error calls the file (a stored run's ``config.yaml``, downloaded
            to a temporary folder); its path by default.

    Raises:
        FileRefused: Missing, a directory or other non-regular file, a symlink loop,
            unreadable, too large, binary or not UTF-8: one line, in a few milliseconds
            whatever the file's size.
    """
    p = check_file(path, key, what, bound, name)
    name = name or str(p)
    try:  # opened without blocking: a FIFO put in its place since the stat cannot hang it
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as f:
            mode = os.fstat(f.fileno()).st_mode
            if not stat.S_ISREG(mode):
                raise FileRefused(key, name, _not_regular(mode, what))
            data = f.read(bound.bytes + 1)
    except OSError as e:
        raise FileRefused(key, name, _unreadable(e)) from None
    if len(data) > bound.bytes:  # grew since the stat
        raise FileRefused(key, name, _too_large(bound.bytes, bound, what, more=True))
    nul = data.find(b"\0")
    if nul >= 0:
        raise FileRefused(key, name, f"is a binary file (a NUL byte at offset {nul}), "
                          f"not a {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FileRefused(key, name, f"is not UTF-8 text ({e.reason}: byte "
                          f"{data[e.start]:#x} at offset {e.start}), not a {what}") from None


def check_file(path: str | Path, key: str, what: str = "file",
               bound: Bound = YAML_BOUND, name: str | None = None) -> Path:
    """``path`` (``~`` expanded) if it names a regular file within ``bound.bytes``, as
    :func:`read_text` checks before it reads; for a file another library reads (an
    Optuna journal).

    Raises:
        FileRefused: See :func:`read_text`.
    """
    p = Path(path).expanduser()
    name = name or str(p)
    try:
        st = p.stat()  # follows links: a loop raises ELOOP here
    except FileNotFoundError:
        raise FileRefused(key, name, f"no such {what} (relative paths start at "
                          f"{Path.cwd()})") from None
    except OSError as e:
        raise FileRefused(key, name, _unreadable(e)) from None
    if not stat.S_ISREG(st.st_mode):
        raise FileRefused(key, name, _not_regular(st.st_mode, what))
    if st.st_size > bound.bytes:
        raise FileRefused(key, name, _too_large(st.st_size, bound, what))
    return p


def _unreadable(e: OSError) -> str:
    why = "a symlink loop" if e.errno == errno.ELOOP else (e.strerror or type(e).__name__)
    return f"cannot be read ({why})"


def _not_regular(mode: int, what: str) -> str:
    kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "a device")
    return f"is {kind}, not a {what}"


def _too_large(size: int, bound: Bound, what: str, more: bool = False) -> str:
    return (f"is {'more than ' if more else ''}{size:,} bytes; a {what} may have at most "
            f"{bound.bytes:,} (the bound on its size)")


def load_yaml(path: str | Path, key: str, what: str = "YAML file",
              bound: Bound = YAML_BOUND, name: str | None = None, plain: bool = False) -> Any:
    """The document in the YAML file at ``path`` (plain data: no Python tags), read by
    :func:`read_text` and composed within ``bound``; ``name`` as there; ``plain`` as in
    :func:`loader`.

    Raises:
        FileRefused: See :func:`read_text`; past ``bound.depth`` or ``bound.nodes``; or a
            YAML error, with the line and column it is at.
    """
    name = name or str(Path(path).expanduser())
    return parse_yaml(read_text(path, key, what, bound, name), name, key, bound, plain)


def parse_yaml(text: str, name: str, key: str, bound: Bound = YAML_BOUND,
               plain: bool = False) -> Any:
    """``text`` read as YAML within ``bound`` (see :func:`load_yaml`); ``name`` is the file
    or field it came from, for the error."""
    if len(text) > bound.bytes:
        raise FileRefused(key, name, _too_large(len(text), bound, "YAML document"))
    try:
        return yaml.load(text, Loader=loader(bound, plain))  # noqa: S506 (a safe loader)
    except yaml.YAMLError as e:
        raise FileRefused(key, _at(name, e), yaml_problem(e)) from None


def _at(name: str, e: yaml.YAMLError) -> str:
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    return f"{name}:{mark.line + 1}:{mark.column + 1}" if mark else name


def is_bound(e: BaseException) -> bool:
    """Whether ``e`` is a YAML document stopped by a bound: this loader's, or libyaml's own
    limit on flow nesting (1,000 levels), which a document deeper still meets first."""
    return isinstance(e, BoundExceeded) or (
        isinstance(e, yaml.MarkedYAMLError) and "maximum nesting depth" in str(e.problem))


def yaml_problem(e: yaml.YAMLError) -> str:
    """What is wrong with a YAML document, on one line; a syntax error says so."""
    if isinstance(e, BoundExceeded):
        return str(e.problem)
    if is_bound(e):
        return _too_deep(YAML_BOUND)
    what = getattr(e, "problem", None) or getattr(e, "context", None) or str(e)
    return "YAML syntax error: " + shown(" ".join(str(what).split()), quote=False)


def load_json(path: str | Path, key: str, what: str = "JSON file",
              bound: Bound = JSON_BOUND, name: str | None = None) -> Any:
    """The JSON value in the file at ``path``, read by :func:`read_text`, nested at most
    ``bound.depth`` levels.

    Raises:
        FileRefused: See :func:`read_text`; not JSON (with line and column); too deep.
    """
    name = name or str(Path(path).expanduser())
    text = read_text(path, key, what, bound, name)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise FileRefused(key, name, f"is not JSON ({e.msg} at line {e.lineno}, column "
                          f"{e.colno}), not a {what}") from None
    except RecursionError:
        raise FileRefused(key, name, _too_deep(bound)) from None
    except ValueError as e:  # an integer of more digits than Python converts
        raise FileRefused(key, name, "holds a value out of range "
                          f"({shown(str(e), quote=False)})") from None
    _check_depth(data, bound, key, name)
    return data


#: A stored trajectory (Parquet): a round of 300 s at 0.1 s is 3,000 rows and about
#: 100 kB; ``nodes`` bounds its rows, ``bytes`` the file, :data:`PARQUET_UNPACKED` what its
#: compressed columns unpack to (a small file can unpack to gigabytes).
PARQUET_BOUND = Bound(bytes=256 << 20, nodes=10_000_000)
PARQUET_UNPACKED = 1 << 30


def read_parquet(path: str | Path, key: str, what: str = "trajectory file",
                 bound: Bound = PARQUET_BOUND, name: str | None = None) -> Any:
    """The table in the Parquet file at ``path`` as a pandas DataFrame, once its size,
    its row count and the size its columns unpack to (from the file's own metadata,
    before any column is read) are within bounds.

    Raises:
        FileRefused: See :func:`check_file`; not Parquet; past a bound.
    """
    import pyarrow.parquet as pq

    p = check_file(path, key, what, bound, name)
    name = name or str(p)
    try:
        meta = pq.ParquetFile(p).metadata
    except Exception as e:  # noqa: BLE001 (pyarrow's errors for a bad file vary)
        why = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise FileRefused(key, name, f"is not a Parquet file ({shown(why, quote=False)})"
                          ) from None
    unpacked = sum(meta.row_group(i).total_byte_size for i in range(meta.num_row_groups))
    if meta.num_rows > bound.nodes:
        raise FileRefused(key, name, f"has {meta.num_rows:,} rows; a {what} may have at most "
                          f"{bound.nodes:,} (the bound on its rows)")
    if unpacked > PARQUET_UNPACKED:
        raise FileRefused(key, name, f"unpacks to {unpacked:,} bytes; a {what} may unpack to "
                          f"at most {PARQUET_UNPACKED:,} (the bound on its size)")
    return pq.read_table(p).to_pandas()


def _too_deep(bound: Bound) -> str:
    return f"nests deeper than {bound.depth} levels (the bound on its nesting)"


def _check_depth(data: Any, bound: Bound, key: str, name: str) -> None:
    """Level by level, keeping only the containers: a learner state is mostly long lists
    of numbers, which are looked at once and never queued."""
    level = [data] if isinstance(data, dict | list) else []
    depth = 0
    while level:
        depth += 1
        if depth > bound.depth:
            raise FileRefused(key, name, _too_deep(bound))
        level = [v for node in level for v in (node.values() if isinstance(node, dict)
                                               else node) if isinstance(v, dict | list)]


# -- the YAML loader --------------------------------------------------------------------
try:
    from yaml.cyaml import CParser as _Parser  # libyaml's events: about 5x faster
except ImportError:  # PyYAML built without libyaml
    from yaml.parser import Parser as _Parser
    from yaml.reader import Reader
    from yaml.scanner import Scanner
else:
    Reader = Scanner = None


class _BoundedComposer(Composer):
    """PyYAML's composer, counting as it goes: the nesting depth of the node being
    composed and, for every finished node, its size with aliases expanded (an alias
    costs the size of the node it names), so a document past its bound stops at the
    node that passes it."""

    bound: Bound = YAML_BOUND
    # libyaml's parser composes in C when asked; these keep composing here, where the
    # bounds are kept
    check_node = Composer.check_node
    get_node = Composer.get_node
    get_single_node = Composer.get_single_node

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(AliasEvent):
            return self._compose_alias(parent, index)
        event = self.peek_event()
        if isinstance(event, ScalarEvent):  # a leaf: nests nothing
            return self._counted(super().compose_node(parent, index), 1)
        mark = event.start_mark
        node = self._compose_nested(parent, index, mark)
        size = 1 + sum(self._sizes[id(c)] for c in _children(node))
        if size > self.bound.nodes:
            raise BoundExceeded(f"expands to more than {self.bound.nodes:,} nodes with its "
                                "aliases (the bound on its size); write the repeated parts "
                                "out or repeat them fewer times", mark)
        return self._counted(node, size)

    def _compose_alias(self, parent: Any, index: Any) -> Any:
        """The node an alias names, which must be finished (not one that holds it)."""
        mark = self.peek_event().start_mark
        node = super().compose_node(parent, index)
        if id(node) not in self._sizes:
            raise BoundExceeded("an alias names a node that holds the alias (a loop)", mark)
        return node

    def _compose_nested(self, parent: Any, index: Any, mark: Any) -> Any:
        """A mapping or a list, one level deeper, within the bound on nesting."""
        self._depth += 1
        if self._depth > self.bound.depth:
            raise BoundExceeded(f"nests deeper than {self.bound.depth} levels (the bound on "
                                "its nesting)", mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def _counted(self, node: Any, size: int) -> Any:
        """``node``, its size with aliases expanded kept."""
        self._sizes[id(node)] = size
        self._nodes.append(node)  # kept alive: an id is a node's only while it lives
        return node


def _children(node: Any) -> Any:
    """The nodes a composed node holds: a list's items, a mapping's keys and values."""
    if isinstance(node, SequenceNode):
        return node.value
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair]
    return ()


class _Named(io.StringIO):
    """Text read from a file, still named by the file (the parser's marks carry it)."""

    def __init__(self, text: str, name: Any):
        super().__init__(text)
        if name is not None:
            self.name = str(name)


def _omegaconf_loader() -> type:
    """OmegaConf's loader class (its floats, no timestamps, duplicate keys refused)."""
    from omegaconf import _utils

    return getattr(_utils, "_hcnm_lab_unbounded", _utils.get_yaml_loader)()


_LOADERS: dict[tuple[Bound, bool], type] = {}


def loader(bound: Bound = YAML_BOUND, plain: bool = False) -> type:
    """The YAML loader class that keeps ``bound``: OmegaConf's resolvers and constructors
    (plain data only), or with ``plain`` PyYAML's ``SafeLoader``'s (YAML 1.1, as
    ``yaml.dump`` writes a run's stored config); libyaml's parser where PyYAML has it;
    :class:`_BoundedComposer`'s composer."""
    cls = _LOADERS.get((bound, plain))
    if cls is not None:
        return cls
    base = yaml.SafeLoader if plain else _omegaconf_loader()
    bases = (_BoundedComposer, _Parser, base)

    def __init__(self: Any, stream: Any) -> None:
        if hasattr(stream, "read"):  # an open file (OmegaConf.load): read it within bound
            text = stream.read(self.bound.bytes + 1)
            if len(text) > self.bound.bytes:
                raise FileRefused("", str(getattr(stream, "name", "a YAML stream")),
                                  _too_large(self.bound.bytes, self.bound, "YAML file",
                                             more=True))
            stream = _Named(text, getattr(stream, "name", None))
        if Reader is None:
            _Parser.__init__(self, stream)
        else:  # the pure-Python parser reads through these
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            _Parser.__init__(self)
        Composer.__init__(self)
        SafeConstructor.__init__(self)
        Resolver.__init__(self)
        self._depth, self._sizes, self._nodes = 0, {}, []

    def construct_yaml_int(self: Any, node: Any) -> int:
        try:
            return base.construct_yaml_int(self, node)
        except ValueError as e:
            raise ConstructorError(None, None, f"an integer out of range ({e})",
                                   node.start_mark) from None

    cls = type("BoundedLoader", bases, {"bound": bound, "__init__": __init__,
                                        "construct_yaml_int": construct_yaml_int})
    cls.add_constructor("tag:yaml.org,2002:int", construct_yaml_int)
    _LOADERS[bound, plain] = cls
    return cls


def bound_omegaconf_loads() -> None:
    """Have every ``OmegaConf.load`` (and ``OmegaConf.create`` of a YAML string) in this
    process read through :func:`loader`: Hydra reads the config group files so, and its
    loader is OmegaConf's. Idempotent. A file past its bound raises
    :class:`BoundExceeded` or :class:`FileRefused`, which name the file."""
    from omegaconf import _utils

    if not hasattr(_utils, "_hcnm_lab_unbounded"):
        _utils._hcnm_lab_unbounded = _utils.get_yaml_loader
        _utils.get_yaml_loader = loader
