"""A process's start-up without CPython's cyclic garbage collector.

Importing MLflow, SQLAlchemy, Hydra, pandas and numba makes a few hundred thousand
objects, and the collector, which runs every 700 new objects and traverses the whole
heap as it grows, spends a third of that time scanning them: measured here, a two-round
run's processes (the run and its tracking helper) took 5.7 CPU seconds with it on and
4.2 with it off throughout. Loading makes
no garbage worth collecting, so :func:`loading` turns the collector off for a block of
imports and set-up, and turns it back on after. The first such block also freezes what it
loaded (:func:`gc.freeze`): modules and classes live as long as the process, and later
collections, which the rounds do need, skip them. A process's first block is therefore its
imports: a frozen object in a reference cycle is never collected, so freezing once, before
any run's objects exist, keeps at most what start-up made.

Only a process's own entry point uses it (the app's ``__main__``, the tracking helper):
importing a module of the library leaves the collector as it was. ``HCNM_STARTUP_GC=on``
in the environment keeps the collector on throughout, to measure what this saves
(``python -m hcnm_lab.bench startup``).
"""

from __future__ import annotations

import contextlib
import gc
import os
from collections.abc import Iterator

_frozen = False


@contextlib.contextmanager
def loading() -> Iterator[None]:
    """Run the block with the collector off; on (as it was) afterwards, even on error.

    A block inside another, or run while the collector is off, changes nothing.
    """
    global _frozen
    if not gc.isenabled() or os.environ.get("HCNM_STARTUP_GC") == "on":
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        if not _frozen:
            gc.freeze()  # what start-up loaded lives as long as the process
            _frozen = True
        gc.enable()
