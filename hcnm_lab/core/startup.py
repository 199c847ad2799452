"""A process's start-up without CPython's cyclic garbage collector.

Importing MLflow, SQLAlchemy, Hydra, pandas and numba makes a few hundred thousand
objects, and the collector, which runs every 700 new objects and traverses the whole
heap as it grows, spent much of a run's start-up scanning them (docs/speed.md: a 2-round
run's processes took 5.7 CPU seconds with it on and 4.2 with it off throughout). Loading
makes no garbage worth collecting, so :func:`loading` turns the collector off for a block
of imports and set-up and turns it back on after, as it was.

A process's entry point (the app's ``__main__``, the tracking helper, and a pytest
worker's collection: :mod:`hcnm_lab.testing`) also freezes what its imports loaded
(``loading(freeze=True)``, :func:`gc.freeze`): modules and classes live as long as the
process, and later collections, which the rounds do need, skip them.
Library code never freezes (a frozen object in a reference cycle is never collected, and
the heap is the caller's): :func:`hcnm_lab.app.run` only pauses the collector while it
sets up. ``HCNM_STARTUP_GC=on`` in the environment keeps the collector on throughout, to
measure what this saves (``python -m hcnm_lab.bench startup``).
"""

from __future__ import annotations

import contextlib
import gc
import os
from collections.abc import Iterator


@contextlib.contextmanager
def loading(freeze: bool = False) -> Iterator[None]:
    """Run the block with the collector off; on (as it was) afterwards, even on error.

    Args:
        freeze: Afterwards, move every object alive to the collector's permanent
            generation (a process's entry point, after its imports).

    A block inside another, or run while the collector is off, changes nothing.
    """
    if not gc.isenabled() or os.environ.get("HCNM_STARTUP_GC") == "on":
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        if freeze:
            gc.freeze()
        gc.enable()
