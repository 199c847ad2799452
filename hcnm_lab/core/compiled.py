"""The compiled kernels' decorator, and where numba keeps them on disk.

numba's on-disk cache (``cache=True``) checks a compiled function against its own source
file only, so a kernel that calls a kernel of another file (the sensing kernels call the
engine's; :func:`hcnm_lab.sensing.kernels.play_and_read` plays a whole behaviour) would
keep the code compiled from that file's old version after an edit. :func:`kernel` keeps
every kernel in one folder per version of all the kernel modules' sources (a hash of
them, under ``$XDG_CACHE_HOME/hcnm_lab/numba/``, or under ``NUMBA_CACHE_DIR`` when it is
set), so a change to any of them compiles them all anew.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numba

#: The modules that define kernels, relative to the package.
KERNEL_MODULES = ("engine/kernels.py", "sensing/kernels.py", "sensing/batch.py",
                  "learning/operant.py")


def sources_digest(root: Path) -> str:
    """A hash of the kernel modules' sources under the package folder ``root``."""
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def cache_dir() -> Path:
    """The folder of this version of the kernels' compiled code."""
    base = os.environ.get("NUMBA_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hcnm_lab" / "numba"
    return Path(base) / sources_digest(Path(__file__).parent.parent)


def kernel(**options):
    """``numba.njit(cache=True, **options)``, its cache in :func:`cache_dir` (numba reads
    the folder when the function is decorated: it is set for that moment only)."""
    def decorate(f):
        config = numba.config
        before = config.CACHE_DIR
        config.CACHE_DIR = str(cache_dir())
        try:
            return numba.njit(cache=True, **options)(f)
        finally:
            config.CACHE_DIR = before
    return decorate
