"""Where the compiled kernels are kept (hcnm_lab/core/compiled.py): numba checks a cached
function against its own file only, so every kernel is kept in a folder named by all
the kernel modules' sources, and an edit to any of them compiles them all anew."""

from __future__ import annotations

import shutil
from pathlib import Path

from numba.core.registry import CPUDispatcher

import hcnm_lab
from hcnm_lab.core import compiled
from hcnm_lab.engine import kernels as engine_kernels
from hcnm_lab.learning import operant
from hcnm_lab.sensing import kernels as sensing_kernels

PACKAGE = Path(hcnm_lab.__file__).parent


def test_every_kernel_is_kept_in_the_folder_of_these_sources():
    found = []
    for module in (engine_kernels, sensing_kernels, operant):
        for name, f in vars(module).items():
            if isinstance(f, CPUDispatcher) and f.__module__ == module.__name__:
                found.append(name)
                # numba's own record of where this function's cache lives
                assert Path(f._cache._cache_path).is_relative_to(compiled.cache_dir()), name
    assert {"run_disk", "read_sectors", "play_and_read", "discretize"} <= set(found)
    assert sorted(str(m) for m in compiled.KERNEL_MODULES) == sorted(
        str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
        if "from hcnm_lab.core.compiled import kernel" in p.read_text())


def test_an_edit_to_any_kernel_module_names_a_new_folder(tmp_path):
    for name in compiled.KERNEL_MODULES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / name, tmp_path / name)
    same = compiled.sources_digest(tmp_path)
    assert same == compiled.sources_digest(PACKAGE) == compiled.cache_dir().name
    seen = {same}
    for name in compiled.KERNEL_MODULES:  # the engine's kernels are called by the sensor's
        path = tmp_path / name
        path.write_text(path.read_text() + "\n# an edit\n")
        seen.add(compiled.sources_digest(tmp_path))
    assert len(seen) == 1 + len(compiled.KERNEL_MODULES)
