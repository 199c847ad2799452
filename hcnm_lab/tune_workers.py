"""``python -m hcnm_lab.tune_workers -m worker=range(N) argv=[...]``: the tuner's workers as
the jobs of one Hydra multirun, so that they run on any Hydra launcher: joblib on this
machine, Ray or submitit on a cluster (conf/tune_workers.yaml).

Started by ``python -m hcnm_lab.tune ... tune.workers=N [hydra/launcher=ray ...]``
(:func:`hcnm_lab.tune.launch_workers`), not by hand. Each job runs ``python -m hcnm_lab.tune
<argv> --worker`` where its launcher put it: trials of the one study, asked of and told to
its Optuna journal, which every worker reads and appends to (on a cluster, a folder every
node sees), until the study's budget is claimed. A worker that fails fails its job, and
the sweep exits non-zero.
"""

from __future__ import annotations

import os
import subprocess
import sys

from omegaconf import DictConfig

#: The environment variable that tells a worker its number (its trials carry it).
ENV_WORKER = "HCNM_TUNE_WORKER"


def _job(cfg: DictConfig) -> int:
    env = {**os.environ, ENV_WORKER: str(cfg.worker)}
    code = subprocess.call([sys.executable, "-m", "hcnm_lab.tune", *cfg.argv, "--worker"],
                           env=env)
    if code != 0:
        raise RuntimeError(f"tune worker {cfg.worker} exited with status {code}")
    return code


def main() -> None:
    import hydra

    from hcnm_lab.config.composition import CONF_DIR

    hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="tune_workers")(_job)()


if __name__ == "__main__":
    main()
