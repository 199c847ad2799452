"""Multi-phase experiments: +experiment=transfer (static, then the mover added)."""

import json
import os
import subprocess
import sys

import pytest

from hcnm_lab.config.experiments import phase_configs

QUICK = ["max_rounds=2", "eval_rounds=0", "sim.round_time_limit_s=30", "tracking=none"]


def test_phase_overrides_follow_the_job_overrides(cfg_for):
    cfg = cfg_for("+experiment=transfer")
    phases = phase_configs(cfg, ["+experiment=transfer", "seed=3", "learner=hrlm"])
    assert [p[0] for p in phases] == ["both/static", "both/dynamic"]
    assert phases[1][1] == ["seed=3", "learner=hrlm", "env=dynamic", "learner.cooling=0.95"]


@pytest.mark.slow
def test_each_arm_runs_its_own_phases_and_the_control_starts_from_scratch(cfg_for):
    arms = {arm: phase_configs(cfg_for("+experiment=transfer", f"experiment.arm={arm}"), [])
            for arm in ("scratch", "both", "P", "V", "keep_T")}
    assert [p[0] for p in arms["scratch"]] == ["scratch/dynamic"]
    # the control and every transfer arm's second phase share the scene and the lambda
    assert arms["scratch"][0][1] == arms["both"][1][1] == ["env=dynamic", "learner.cooling=0.95"]
    assert arms["P"][1][1][-1] == "learner.carry=P"
    assert arms["keep_T"][1][1][-1] == "learner.restart_temperature=false"


def test_an_unknown_arm_is_one_line_naming_the_arms(cfg_for):
    import pytest

    from hcnm_lab.core.errors import ConfigError

    with pytest.raises(ConfigError, match=r"experiment.arm: must be one of scratch, both"):
        phase_configs(cfg_for("+experiment=transfer", "experiment.arm=nope"), [])


@pytest.mark.slow
def test_transfer_runs_both_phases_and_warm_starts_the_second(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "hcnm_lab", "+experiment=transfer", "hydra.mode=RUN", *QUICK,
         f"hydra.run.dir={tmp_path}/run"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "HYDRA_FULL_ERROR": "1"})
    assert out.returncode == 0, out.stderr
    first = tmp_path / "run" / "phase0_both_static_learner.json"
    second = tmp_path / "run" / "phase1_both_dynamic_learner.json"
    assert first.exists() and second.exists()
    a = json.loads(first.read_text())
    assert a["learner"] == "hcnm" and a["scalars"]["decisions"] > 0


def test_each_phase_after_the_first_starts_from_the_previous_state(cfg_for, tmp_path):
    from hcnm_lab.app import run
    from hcnm_lab.config.experiments import run_phases

    seen = []

    def spy(cfg, job, save_state=None):
        seen.append((job["phase"], cfg.learner.init_from, cfg.learner.cooling, cfg.env.name,
                     cfg.experiment.name))
        return run(cfg, job, save_state=save_state)

    cfg = cfg_for("+experiment=transfer", *QUICK)
    summaries = run_phases(cfg, {}, ["+experiment=transfer", *QUICK], spy,
                           lambda ovs: cfg_for(*ovs), state_dir=tmp_path)
    assert [s.phase for s in summaries] == ["both/static", "both/dynamic"]
    # each phase is a run of the job's experiment (its MLflow experiment when the job
    # runs alone, hydra.mode=RUN), not of hcnm-<scene>
    assert seen[0] == ("both/static", None, cfg.learner.cooling, "static", "transfer")
    assert seen[1] == ("both/dynamic", str(tmp_path / "phase0_both_static_learner.json"),
                       0.95, "dynamic", "transfer")
