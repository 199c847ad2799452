"""Files written whole or not at all: what a full disk or a kill stops half-way leaves
the file that was there as it was, never a part of the new one."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from pathlib import Path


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
