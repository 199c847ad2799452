"""Benchmarks: engine speed and learning quality. Not timed tests.

``python -m hcnm_lab.bench [--ticks N] [--engines events ticks] [--repeats 3] [--rounds 5]
[--seeds 4] [--json]``: each scenario headless for a fixed number of ticks with a random
behaviour policy (engine + sensing + collision checks; the fastest of three passes), on
one core, plus the scaled scene (1,000 static and 20 moving obstacles), plus five whole
learning rounds of four seeds of each learner in ``mixed`` (engine, sensing and learner
together); each row on the event engine and on the per-tick reference, with their ratio
(``vs_ticks``) measured in the same run.

``python -m hcnm_lab.bench profile [--learners ...] [--scene S] [--json]``: where a
decision's time goes (CPU microseconds per decision in sensing, discretization, the
learner's act and learn, the engine, and the rest), on each engine. On the event engine
the compiled reading and grading run inside the engine's call (one call a decision:
:func:`hcnm_lab.sensing.kernels.play_and_read`), so "sensing" and "discretize" there
are the Python that turns the kernel's numbers into a perception.

``python -m hcnm_lab.bench learning [--seeds N] [--scenes ...] [--learners ...] [--json]``:
full runs (default ``max_rounds`` = 10), one JSON line per scene and learner (the keys:
:func:`summarise`): converged share, median converged round, mean convergence time,
evaluation success and median evaluation collisions, the evaluation round's SPL, outcome
split (success / collision / timeout), near misses and least clearance (means over runs,
:mod:`hcnm_lab.core.metrics`), collisions per round, and counts over learning rounds 4 and
later (``late_collisions``; ``lock_rounds``, rounds with more than 100 collisions, the
mark of a lock). Config overrides (every ``key=value`` argument)
may stand anywhere; every config is composed and validated once before any run. Seeds of the tuning
range (:mod:`hcnm_lab.config.seedsets`) are refused: a reported number never rests on them.
Tuning is :mod:`hcnm_lab.tune`.

``--runs-csv PATH`` also writes each run's own result (one CSV row per scene, learner and
seed), which ``python -m hcnm_lab.report.aggregate PATH`` aggregates across scenes.

``python -m hcnm_lab.bench tracking [--repeats N] [--uri URI]``: what MLflow logging
costs a whole 10-round ``mixed`` run, against ``tracking=none``, with the background
helper and inline (one JSON line per mode: median wall time, overhead).

``python -m hcnm_lab.bench sweep [--pairs 2] [--experiment paper] [overrides ...]``: the
experiment's sweep with MLflow against the same sweep with ``tracking=none``, taking turns,
each in a fresh folder (:func:`sweep_cost`): wall time, the CPU of every process it
started by role (workers, tracking helpers, the launcher), and the stored runs' statuses;
a JSON line per sweep and per pair (the ratios). It exits 1 if a sweep fails or a run is
not FINISHED: a sweep whose records were not all stored is not a measurement.

``python -m hcnm_lab.bench startup [--repeats N] [--scene S]``: the CPU a short run's
processes take to start, loading with the collector off (:mod:`hcnm_lab.core.startup`) and
with it on (:func:`startup_cost`).

``python -m hcnm_lab.bench curves --learners ... --scenes ... --rounds N --out DIR``:
sample-efficiency curves over a long budget of learning rounds, resumable
(:mod:`hcnm_lab.report.curves`).

``python -m hcnm_lab.bench gym [--scene S] [--num-envs 16] [--seconds 5] [--modes ...]
[--irsim PYTHON]``: the Gymnasium door's speed with random actions (:func:`gym_speed`): the
single env (the loop of Gymnasium's ``benchmark_step``, counting ticks too) and
``gymnasium.make_vec`` of ``--num-envs`` copies, batched
(:class:`hcnm_lab.gym.NavVectorEnv`, make_vec's default), sync and async, in steps per
second and simulated seconds per second (a step here is one leaf behaviour, several 0.1 s
ticks); with ``--irsim``, a Python that has ir-sim, the peer's own benchmark
(docs/peers/irsim) in the same run, one 0.1 s tick a step.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from hcnm_lab.config.assemble import EVAL_MEASURES, one_run
from hcnm_lab.config.composition import compose
from hcnm_lab.core.metrics import OUTCOMES
from hcnm_lab.engine.sim import ENGINES

SCENES = ("static", "dynamic", "mixed", "utrap")
#: The repository (docs/peers/irsim is the peer benchmark).
ROOT = Path(__file__).resolve().parent.parent
LEARNERS = ("hcnm", "cnm", "hrlm")


def engine_speed(scene: str, ticks: int, seed: int = 0, engine: str = "events",
                 repeats: int = 3) -> dict[str, Any]:
    """Ticks per second of engine + sensing + collision checks under a random policy:
    the fastest of ``repeats`` passes over the same rounds (a pass of 100,000 ticks
    lasts a fifth of a second, short enough for a busy moment of the machine to slow
    it by a fifth), as :func:`learner_speed` keeps its fastest."""
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.engine.kernels import warm_up as warm_up_engine
    from hcnm_lab.sensing.kernels import warm_up

    warm_up()
    warm_up_engine()
    s, w = assemble([f"env={scene}", f"sim.engine={engine}"], record=False,
                    path_ratio=False)
    leaves = [b for tree in s.behaviours.subtasks.values() for root in tree
              for _, b in root.leaves()]
    cmds = [b.command(w.stand_still_ticks) for b in leaves]
    eng = w.engine

    def choices():
        """The behaviours ``rng.integers(len(cmds))`` picks one call at a time, drawn
        4,096 at a time: the same numbers (NumPy draws them alike), without the
        microsecond a single draw costs, a tenth of a decision here."""
        rng = np.random.default_rng(seed)
        while True:
            yield from rng.integers(len(cmds), size=4096).tolist()

    def agent():
        while True:
            w.perceive()
            out = yield eng.execute(cmds[next(choice)])
            if out.arrived or out.timed_out:
                return

    choice = choices()
    env = eng.reset()  # builds the scene's free-region grid, outside the timed region
    env.run(until=env.process(agent()))
    secs = math.inf
    for _ in range(repeats):
        choice = choices()  # the timed rounds are those without the warm-up
        done = 0
        t0 = time.perf_counter()
        while done < ticks:
            env = eng.reset()
            env.run(until=env.process(agent()))
            done += eng.tick
        secs = min(secs, time.perf_counter() - t0)
    return {"scenario": scene, "engine": engine, "ticks": done, "seconds": round(secs, 4),
            "ticks_per_s": round(done / secs, 1)}


def learner_speed(learner: str, scene: str = "mixed", rounds: int = 5, seeds: int = 4,
                  repeats: int = 3, engine: str = "events") -> dict[str, Any]:
    """Ticks and decisions per second of whole learning rounds (engine, sensing and the
    learner's act and learn), trajectory recording on, tracking off: rounds 2 to
    ``rounds + 1`` of seeds 0 to ``seeds - 1`` (round 1 of each is played first, untimed:
    it compiles the scene's free-region grid), the fastest of ``repeats`` passes over the
    same rounds. A learner that converges plays short rounds, so one seed's rounds last
    a few tens of milliseconds: too short to time alone on a shared machine."""
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.engine.kernels import warm_up as warm_up_engine
    from hcnm_lab.runner import play_round
    from hcnm_lab.sensing.kernels import warm_up

    warm_up()
    warm_up_engine()
    best: tuple[float, int, int] | None = None
    for _ in range(repeats):
        secs = 0.0
        ticks = decisions = 0
        for seed in range(seeds):
            _, w = assemble([f"env={scene}", f"learner={learner}", f"seed={seed}",
                             f"sim.engine={engine}"])
            play_round(w)
            t0 = time.perf_counter()
            for _ in range(rounds):
                res = play_round(w)
                ticks += w.engine.tick
                decisions += int(res.records["round/decisions"])
            secs += time.perf_counter() - t0
        if best is None or secs < best[0]:
            best = (secs, ticks, decisions)
    secs, ticks, decisions = best
    return {"scenario": f"{scene}+{learner}", "engine": engine, "ticks": ticks,
            "decisions": decisions, "seconds": round(secs, 4),
            "ticks_per_s": round(ticks / secs, 1),
            "decisions_per_s": round(decisions / secs, 1)}


#: The stages of a decision that :func:`profile` times: (label, part, method).
STAGES = (("sensing", "sensor", "read_row"), ("sensing", "sensor", "readings"),
          ("discretize", "space", "perceive"), ("discretize", "space", "perceive_coded"),
          ("learner act", "learner", "act"), ("engine", "engine", "execute"),
          ("learner learn", "learner", "learn"))


def profile(learner: str, scene: str = "mixed", rounds: int = 5, seed: int = 0,
            engine: str = "events") -> dict[str, Any]:
    """Where a decision's time goes in whole learning rounds: CPU microseconds per
    decision in each of :data:`STAGES` and in the rest (the round loop, records), from
    process CPU time (so another job on the machine does not inflate it; the timers
    themselves add about 0.5 us per stage)."""
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.engine.kernels import warm_up as warm_up_engine
    from hcnm_lab.runner import play_round
    from hcnm_lab.sensing.kernels import warm_up

    warm_up()
    warm_up_engine()
    _, w = assemble([f"env={scene}", f"learner={learner}", f"seed={seed}",
                     f"sim.engine={engine}"])
    play_round(w)
    spent = dict.fromkeys([label for label, _, _ in STAGES], 0.0)
    inside = dict.fromkeys(spent, 0)  # a stage's method that calls another of its own
    clock = time.process_time

    def timed(label, f):
        def g(*a, **k):
            if inside[label]:  # counted by the call it is inside
                return f(*a, **k)
            inside[label] += 1
            t = clock()
            try:
                return f(*a, **k)
            finally:
                spent[label] += clock() - t
                inside[label] -= 1
        return g

    for label, part, method in STAGES:
        obj = getattr(w, part)
        setattr(obj, method, timed(label, getattr(obj, method)))
    decisions = 0
    t0 = clock()
    for _ in range(rounds):
        decisions += int(play_round(w).records["round/decisions"])
    total = clock() - t0
    us = {k: round(v / decisions * 1e6, 1) for k, v in spent.items()}
    us["rest"] = round((total - sum(spent.values())) / decisions * 1e6, 1)
    return {"scenario": f"{scene}+{learner}", "engine": engine, "decisions": decisions,
            "cpu_us_per_decision": round(total / decisions * 1e6, 1), "stages_us": us}


def _one_run(args: tuple[str, str, int, list[str]]) -> dict[str, Any]:
    return one_run(*args)


def _median(values: list[float]) -> float | None:
    vals = [v for v in values if not math.isnan(v)]
    return float(statistics.median(vals)) if vals else None


def summarise(rs: list[dict[str, Any]]) -> dict[str, Any]:
    """One row of :func:`learning` from the :func:`one_run` results of one scene and
    learner: the converged share, median converged round and mean convergence time
    (over the runs that converged), the evaluation round's success share and median
    collisions and path ratio, mean collisions per learning round over all rounds and
    over rounds 4 and later (None when no run had a round 4), and the lock count."""
    converged = [r for r in rs if not math.isnan(r["converged_round"])]
    return {
        "runs": len(rs),
        "converged_share": round(len(converged) / len(rs), 3) if rs else math.nan,
        **{k: _mean3([r.get(k, math.nan) for r in rs]) for k in EVAL_MEASURES},
        **_convergence(converged),
        "eval_success": _mean3([r["eval_success"] for r in rs]),
        "eval_collisions_median": _median([r["eval_collisions"] for r in rs]),
        "eval_path_ratio_median": _median([r["eval_path_ratio"] for r in rs]),
        **_collisions(rs),
        "mean_wall_s": _rounded_mean([r["wall_s"] for r in rs], 2),
    }


def _convergence(converged: list[dict[str, Any]]) -> dict[str, Any]:
    """The median converged round and the mean convergence time of the runs that
    converged (None if none did)."""
    rounds = [r["converged_round"] for r in converged]
    return {"median_converged_round": statistics.median(rounds) if rounds else None,
            "mean_convergence_time_s": _rounded_mean([r["convergence_time_s"]
                                                      for r in converged], 1)}


def _collisions(rs: list[dict[str, Any]]) -> dict[str, Any]:
    """Collisions per learning round over all rounds and over rounds 4 and later (None
    over no rounds), and the late collisions and lock rounds of all the runs."""
    rounds, late_rounds = sum(r["rounds"] for r in rs), sum(r["late_rounds"] for r in rs)
    return {
        "collisions_per_round": (round(sum(r["collisions"] for r in rs) / rounds, 2)
                                 if rounds else None),
        "late_collisions_per_round": (round(sum(r["late_collisions"] for r in rs)
                                            / late_rounds, 2) if late_rounds else None),
        "late_collisions": int(sum(r["late_collisions"] for r in rs)),
        "lock_rounds": int(sum(r["lock_rounds"] for r in rs)),
    }


def _rounded_mean(values: list[float], digits: int) -> float | None:
    """The mean of ``values`` to ``digits`` decimals; None if there are none."""
    return round(statistics.fmean(values), digits) if values else None


def _mean3(values: list[float]) -> float | None:
    """The mean of the values that are not NaN, to 3 decimals; None if none is."""
    vals = [v for v in values if not math.isnan(v)]
    return round(statistics.fmean(vals), 3) if vals else None


def _pct(v: float | None) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.0%}"


def _num(v: float | None, fmt: str = "g") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def rows_markdown(rows: list[dict[str, Any]]) -> str:
    """:func:`learning` rows as a Markdown table, with a last line per learner: the mean
    converged share over the rows' scenes (each scene weighing the same)."""
    head = ("| scene | learner | runs | converged | median round | mean convergence time (s) "
            "| eval reached goal | eval collisions, median | collisions per round, rounds "
            "4+ | eval SPL | eval success / collision / timeout |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    lines = [head]
    for r in rows:
        split = " / ".join(_pct(r.get(f"eval_outcome_{o}")) for o in OUTCOMES)
        lines.append(f"| {r['scene']} | {r['learner']} | {r['runs']} | "
                     f"{_pct(r['converged_share'])} | {_num(r['median_converged_round'])} | "
                     f"{_num(r['mean_convergence_time_s'], '.0f')} | {_pct(r['eval_success'])} | "
                     f"{_num(r['eval_collisions_median'])} | "
                     f"{_num(r['late_collisions_per_round'])} | {_num(r.get('eval_spl'), '.2f')} "
                     f"| {split} |")
    for le in dict.fromkeys(r["learner"] for r in rows):
        mine = [r for r in rows if r["learner"] == le]

        def mean(key: str, rs: list = mine) -> float | None:
            vals = [r[key] for r in rs if r.get(key) is not None]
            return statistics.fmean(vals) if vals else None
        split = " / ".join(_pct(mean(f"eval_outcome_{o}")) for o in OUTCOMES)
        lines.append(f"| mean of {len(mine)} scenes | {le} | | "
                     f"{mean('converged_share'):.1%} | | | | | | "
                     f"{_num(mean('eval_spl'), '.2f')} | {split} |")
    return "\n".join(lines)


def write_runs_csv(path: Path, runs: list[dict[str, Any]]) -> None:
    """Every run's result as one CSV row, written whole (:func:`hcnm_lab.core.files.write_whole`),
    with ``success`` (1 if the run converged) and ``phase`` (empty) beside
    :func:`hcnm_lab.config.assemble.one_run`'s keys: the columns the report's tables read."""
    import pandas as pd

    from hcnm_lab.core.files import write_whole

    frame = pd.DataFrame(runs)
    frame.insert(3, "success", (~frame["converged_round"].isna()).astype(float))
    frame.insert(4, "phase", "")
    write_whole(path, lambda tmp: frame.to_csv(tmp, index=False))


def check_configs(scenes: list[str], learners: list[str], extra: list[str]) -> None:
    """:func:`hcnm_lab.config.assemble.check_configs`, its error a line of the benchmark's.

    Raises:
        SystemExit: One line naming what is wrong (``bench: env=... learner=...: ...``).
    """
    from hcnm_lab.config.assemble import check_configs as check
    from hcnm_lab.core.errors import UserError

    try:
        check(scenes, learners, extra)
    except UserError as e:
        raise SystemExit(f"bench: {e}") from None


def learning(seeds: int, scenes: list[str], learners: list[str], extra: list[str],
             jobs: int, seed_offset: int = 0,
             keep: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Run every (scene, learner, seed) and summarise per scene and learner; each run's
    own result (:func:`hcnm_lab.config.assemble.one_run`) is appended to ``keep`` if given."""
    check_configs(scenes, learners, extra)
    tasks = [(sc, le, sd, extra) for sc in scenes for le in learners
             for sd in range(seed_offset, seed_offset + seeds)]
    runs = _run_all(tasks, jobs)
    if keep is not None:
        keep.extend(runs)
    out = []
    for sc in scenes:
        for le in learners:
            rs = [r for r in runs if r["scene"] == sc and r["learner"] == le]
            out.append({"scene": sc, "learner": le, **summarise(rs)})
    return out


def _run_all(tasks: list[tuple[str, str, int, list[str]]], jobs: int) -> list[dict[str, Any]]:
    """Every task's :func:`one_run` result, in order: on ``jobs`` processes, or in this
    one for a single job. Progress on stderr: the runs done so far, a line at most every
    :data:`PROGRESS_S` seconds, and one at the end."""
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as ex:
            return _with_progress(ex.map(_one_run, tasks), len(tasks))
    return _with_progress(map(_one_run, tasks), len(tasks))


#: Seconds between two progress lines of a long benchmark.
PROGRESS_S = 10.0


def _with_progress(results: Any, total: int) -> list[dict[str, Any]]:
    t0 = last = time.perf_counter()
    out = []
    for i, r in enumerate(results, 1):
        out.append(r)
        now = time.perf_counter()
        if now - last >= PROGRESS_S or i == total:
            print(f"learning: {i}/{total} runs ({now - t0:.0f} s)", file=sys.stderr, flush=True)
            last = now
    return out


def tracking_cost(repeats: int, uri: str, scene: str = "mixed",
                  extra: list[str] | None = None) -> list[dict[str, Any]]:
    """Wall time of a whole 10-round run (compose, build, rounds, logging) in ``scene``,
    in this process after one warm-up run each, with ``tracking=none`` and with
    ``tracking=mlflow`` into ``uri``: with the background helper (the default), taking
    turns with ``none`` so that drift on the machine hits both alike, then inline
    (``tracking.background=false``, which loads MLflow into this process). Garbage is
    collected before each run; the median of ``repeats`` is kept.

    Rows: ``mode``, ``median_s``, ``runs``, and ``overhead`` (fraction over ``none``)."""
    import gc

    from hcnm_lab.app import run

    modes = {"none": ["tracking=none"],
             "mlflow": ["tracking=mlflow", f"tracking.uri={uri}"],
             "mlflow_inline": ["tracking=mlflow", f"tracking.uri={uri}",
                               "tracking.background=false"]}
    base = [f"env={scene}", "max_rounds=10", "tracking.progress=false", *(extra or [])]
    times: dict[str, list[float]] = {m: [] for m in modes}
    for group in (("none", "mlflow"), ("mlflow_inline",)):
        for i in range(repeats + 1):
            for m in group:
                gc.collect()
                t0 = time.perf_counter()
                run(compose([*base, *modes[m]]))
                if i:  # the first round of runs warms caches and imports
                    times[m].append(time.perf_counter() - t0)
    none = float(np.median(times["none"]))
    return [{"mode": m, "scene": scene, "runs": len(ts), "median_s": round(float(np.median(ts)), 4),
             "overhead": round(float(np.median(ts)) / none - 1.0, 4)}
            for m, ts in times.items()]


def startup_cost(repeats: int, scene: str = "mixed") -> list[dict[str, Any]]:
    """CPU and wall time of ``python -m hcnm_lab env=<scene> max_rounds=2`` into a fresh
    SQLite store: the run's process and its tracking helper, as they start (the collector
    off while they load, :mod:`hcnm_lab.core.startup`) and with ``HCNM_STARTUP_GC=on`` (the
    collector on throughout), taking turns so that drift on the machine hits both alike.
    One warm-up run each; the median of ``repeats`` is kept.

    Rows: ``mode``, ``runs``, ``median_cpu_s`` (user + system, both processes),
    ``median_wall_s``."""
    import resource
    import subprocess

    def cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    modes = {"collector_off_while_loading": {}, "collector_on": {"HCNM_STARTUP_GC": "on"}}
    got: dict[str, list[tuple[float, float]]] = {m: [] for m in modes}
    with tempfile.TemporaryDirectory(prefix="hcnm-bench-") as d:
        for i in range(repeats + 1):
            for m, env in modes.items():
                db = Path(d) / f"{m}-{i}.db"
                c0, t0 = cpu(), time.perf_counter()
                p = subprocess.run(
                    [sys.executable, "-m", "hcnm_lab", f"env={scene}", "max_rounds=2",
                     "tracking.progress=false", f"tracking.uri=sqlite:///{db}",
                     f"hydra.run.dir={Path(d) / 'out'}"],
                    cwd=d, env={**os.environ, **env}, capture_output=True, text=True)
                if p.returncode != 0:
                    raise RuntimeError(f"the run failed: {p.stderr.strip()[-500:]}")
                if i:  # the first of each warms the disk's caches
                    got[m].append((cpu() - c0, time.perf_counter() - t0))
    return [{"mode": m, "scene": scene, "runs": len(v),
             "median_cpu_s": round(float(np.median([c for c, _ in v])), 3),
             "median_wall_s": round(float(np.median([w for _, w in v])), 3)}
            for m, v in got.items()]


def main(argv: list[str] | None = None) -> None:
    """Command line: see the module docstring."""
    argv = sys.argv[1:] if argv is None else argv
    commands = {"learning": _learning_main, "profile": _profile_main,
                "tracking": _tracking_main, "curves": _curves_main,
                "gym": _gym_main, "startup": _startup_main, "sweep": _sweep_main}
    if argv and argv[0] in commands:
        commands[argv[0]](argv[1:])
    else:
        _speed_main(argv)


def _curves_main(argv: list[str]) -> None:
    from hcnm_lab.report.curves import main as curves

    raise SystemExit(curves(argv))


#: ``bench gym --modes``: make_vec's vectorization mode of each.
VECTOR_MODES = {"batched": "vector_entry_point", "sync": "sync", "async": "async"}


def gym_speed(scene: str = "mixed", num_envs: int = 16, seconds: float = 5.0,
              modes: tuple[str, ...] = tuple(VECTOR_MODES),
              seed: int = 0) -> list[dict[str, Any]]:
    """Steps per second of ``hcnm_lab/Nav-v0`` under random actions, reset at each
    episode's end: one env, then ``make_vec`` of ``num_envs`` in each of ``modes`` (a
    vector step counts ``num_envs`` steps). Each row also has the simulated seconds per
    wall second (the ticks the steps played, times 0.1 s)."""
    import gymnasium

    import hcnm_lab.gym  # noqa: F401 (registers the id)

    rows = []
    env = gymnasium.make("hcnm_lab/Nav-v0", scene=scene)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    steps, ticks, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, info = env.step(env.action_space.sample())
        steps, ticks = steps + 1, ticks + info["ticks"]
        if term or trunc:
            env.reset()
    wall = time.perf_counter() - t0
    dt = env.unwrapped.engine.dt
    rows.append({"env": f"{scene}, 1 env", "steps": steps, "seconds": round(wall, 3),
                 "steps_per_s": round(steps / wall), "sim_s_per_s": round(ticks * dt / wall)})
    env.close()
    for mode in modes:
        vec = gymnasium.make_vec("hcnm_lab/Nav-v0", num_envs=num_envs, scene=scene,
                                 vectorization_mode=VECTOR_MODES.get(mode, mode))
        vec.reset(seed=seed)
        vec.action_space.seed(seed)
        steps, ticks, t0 = 0, 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            _, _, _, _, info = vec.step(vec.action_space.sample())
            # an env that ended resets on its next step, which plays no behaviour: count
            # the envs whose step played one (Gymnasium's mask ``_ticks``)
            played = info.get("_ticks", np.ones(num_envs, dtype=bool))
            steps += int(np.sum(played))
            ticks += int(np.sum(np.where(played, info.get("ticks", 0), 0)))
        wall = time.perf_counter() - t0
        vec.close()
        rows.append({"env": f"{scene}, make_vec {num_envs} {mode}", "steps": steps,
                     "seconds": round(wall, 3), "steps_per_s": round(steps / wall),
                     "sim_s_per_s": round(ticks * dt / wall)})
    return rows


def irsim_speed(python: str, steps: int = 3000) -> dict[str, Any]:
    """ir-sim's own benchmark (docs/peers/irsim/bench.py, lidar scene) run by ``python``."""
    import re
    import subprocess

    here = ROOT / "docs" / "peers" / "irsim"
    proc = subprocess.run([python, "bench.py", str(steps), "scene.yaml"], cwd=here,
                          capture_output=True, text=True, env={**os.environ,
                                                               "MPLBACKEND": "Agg"})
    m = re.search(r"steps_per_s=(\d+)", proc.stdout)
    if proc.returncode != 0 or m is None:
        raise SystemExit(f"bench: ir-sim's benchmark failed with {python}: "
                         f"{(proc.stderr or proc.stdout).strip().splitlines()[-1:]}")
    version = subprocess.run([python, "-c", "from importlib.metadata import version; "
                              "print(version('ir-sim'))"], capture_output=True,
                             text=True).stdout.strip() or "?"
    return {"env": f"ir-sim {version}, lidar scene (1 tick a step)", "steps": steps,
            "steps_per_s": int(m.group(1)), "sim_s_per_s": round(int(m.group(1)) * 0.1)}


def _gym_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench gym")
    p.add_argument("--scene", default="mixed")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--seconds", type=float, default=5.0, help="wall seconds per row")
    p.add_argument("--modes", nargs="*", default=list(VECTOR_MODES),
                   choices=list(VECTOR_MODES),
                   help="batched: hcnm_lab.gym.NavVectorEnv, make_vec's default; sync, "
                   "async: Gymnasium's own vector envs over the single env")
    p.add_argument("--irsim", metavar="PYTHON", help="a Python with ir-sim installed")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    rows = gym_speed(a.scene, a.num_envs, a.seconds, tuple(a.modes))
    if a.irsim:
        rows.append(irsim_speed(a.irsim))
        ref = rows[-1]["steps_per_s"]
        for r in rows[:-1]:
            r["vs_irsim"] = round(r["steps_per_s"] / ref, 1)
    single = rows[0]["steps_per_s"]
    for r in rows[1:]:
        if "make_vec" in r["env"]:
            r["vs_single"] = round(r["steps_per_s"] / single, 2)
    for r in rows:
        if a.json:
            print(json.dumps(r))
        else:
            extra = "".join(f"  {k}={r[k]}" for k in ("vs_single", "vs_irsim") if k in r)
            print(f"{r['env']:>42} {r['steps_per_s']:>9,} steps/s "
                  f"{r['sim_s_per_s']:>9,} sim s/s{extra}")


def _is_override(arg: str) -> bool:
    """A Hydra override (``key=value``, ``+key=value``, ``~key``), not a name."""
    return "=" in arg or arg.startswith("~")


def _learning_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench learning")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--seed-offset", type=int, default=0,
                   help="first seed (held-out seeds check a tuned value)")
    p.add_argument("--scenes", nargs="+", default=list(SCENES), help="scene names (env=<name>) or paths to scene files (path/to/scene.yaml)")
    p.add_argument("--learners", nargs="+", default=list(LEARNERS))
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--json", action="store_true")
    p.add_argument("--markdown", action="store_true", help="rows as a Markdown table")
    p.add_argument("--runs-csv", metavar="PATH", help="also write every run's own result "
                   "to this CSV (one row per scene, learner and seed; python -m "
                   "hcnm_lab.report.aggregate PATH aggregates it across scenes)")
    p.add_argument("overrides", nargs="*", help="config overrides, e.g. max_rounds=5 "
                   "(anywhere on the line: key=value and ~key are overrides)")
    a = p.parse_args(argv)
    _take_overrides(a, argv)
    for name in ("scenes", "learners"):
        if not getattr(a, name):
            raise SystemExit(f"bench: --{name} names no {name[:-1]}; "
                             f"key=value and ~key arguments are overrides")
    from hcnm_lab.config.seedsets import check_report_seeds
    from hcnm_lab.core.errors import UserError

    try:
        check_report_seeds(range(a.seed_offset, a.seed_offset + a.seeds), "bench")
    except UserError as e:
        raise SystemExit(str(e)) from None
    t0 = time.perf_counter()
    runs: list[dict[str, Any]] = []
    rows = learning(a.seeds, a.scenes, a.learners, a.overrides, a.jobs, a.seed_offset, runs)
    if a.runs_csv:
        write_runs_csv(Path(a.runs_csv), runs)
    if a.markdown:
        print(rows_markdown(rows))
    else:
        for r in rows:
            print(json.dumps(r) if a.json else _learning_line(r))
    print(f"# {len(rows)} rows in {time.perf_counter() - t0:.1f} s wall, "
          f"{a.jobs} jobs", file=sys.stderr)


def _take_overrides(a: argparse.Namespace, argv: list[str]) -> None:
    """Move what ``--scenes`` and ``--learners`` took that is an override (key=value,
    ~key) to the overrides, in the order given: ``--scenes static x=1`` reads the
    override as a scene."""
    taken = {x for x in a.scenes + a.learners if _is_override(x)}
    a.overrides = [x for x in argv if x in taken or x in a.overrides]
    a.scenes = [x for x in a.scenes if x not in taken]
    a.learners = [x for x in a.learners if x not in taken]


def _learning_line(r: dict[str, Any]) -> str:
    """One :func:`learning` row as a line of text."""
    return (f"{r['scene']:>8} {r['learner']:>5} runs={r['runs']} "
            f"converged={r['converged_share']:.0%} "
            f"median_round={r['median_converged_round']} "
            f"mean_time_s={r['mean_convergence_time_s']} "
            f"eval_success={r['eval_success']} "
            f"eval_collisions_median={r['eval_collisions_median']}")


def _profile_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench profile")
    p.add_argument("--learners", nargs="+", default=list(LEARNERS))
    p.add_argument("--scene", default="mixed")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--engines", nargs="+", default=list(ENGINES))
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    for le in a.learners:
        for e in a.engines:
            r = profile(le, a.scene, a.rounds, engine=e)
            if a.json:
                print(json.dumps(r))
                continue
            parts = "  ".join(f"{k} {v:.1f}" for k, v in r["stages_us"].items())
            print(f"{r['scenario']:>12} {e:>6} {r['cpu_us_per_decision']:7.1f} us/decision"
                  f" (CPU):  {parts}")


#: ``bench sweep``'s roles: a process whose command line holds the key is the value.
SWEEP_ROLES = {"tracking.helper": "helpers", "tracking.parent_run": "parent_run",
               "LokyProcess": "workers", "resource_tracker": "other", "-m hcnm_lab": "launcher"}


def sweep_cost(pairs: int, experiment: str = "paper", extra: list[str] | None = None,
               interval_s: float = 0.2) -> list[dict[str, Any]]:
    """The experiment's sweep (``python -m hcnm_lab -m +experiment=<experiment>``) with
    ``tracking=none`` and with MLflow (the default), taking turns ``pairs`` times, each in
    a fresh temporary folder (so a fresh SQLite store), nothing else of this process
    running meanwhile. Each sweep's processes are sampled every ``interval_s`` (psutil:
    user + system CPU, the largest seen a process), by role (:data:`SWEEP_ROLES`; a
    process loses what it spent after its last sample, and one that lives less than an
    interval may not be seen at all: the long-lived workers and helpers are what counts).

    Rows: per sweep ``pair``, ``mode``, ``rc``, ``wall_s``, ``cpu_s``, ``cpu_by_role``
    and, with MLflow, ``runs`` (status -> count in the store); per pair ``ratio_wall``
    and ``ratio_cpu`` (MLflow over none)."""
    rows: list[dict[str, Any]] = []
    for pair in range(1, pairs + 1):
        got = {}
        for mode, flags in (("none", ["tracking=none"]), ("mlflow", [])):
            row = _one_sweep(experiment, [*flags, *(extra or [])], interval_s)
            row = {"pair": pair, "mode": mode, **row}
            print(f"bench sweep: pair {pair}/{pairs}, {mode}: {row['wall_s']} s, "
                  f"{row['cpu_s']} CPU-s", file=sys.stderr, flush=True)
            rows.append(row)
            got[mode] = row
        rows.append({"pair": pair,
                     "ratio_wall": round(got["mlflow"]["wall_s"] / got["none"]["wall_s"], 3),
                     "ratio_cpu": round(got["mlflow"]["cpu_s"] / got["none"]["cpu_s"], 3)})
    return rows


def _one_sweep(experiment: str, overrides: list[str], interval_s: float) -> dict[str, Any]:
    """One sweep in a fresh folder: its wall time, its processes' CPU, its stored runs."""
    import sqlite3
    import subprocess

    import psutil

    with tempfile.TemporaryDirectory(prefix="hcnm-bench-sweep-") as d:
        cmd = [sys.executable, "-m", "hcnm_lab", "-m", f"+experiment={experiment}",
               f"hydra.sweep.dir={Path(d) / 'multirun'}", *overrides]
        cpu: dict[int, tuple[str, float]] = {}
        t0 = time.perf_counter()
        with open(Path(d) / "sweep.log", "w") as log:
            proc = subprocess.Popen(cmd, cwd=d, stdout=log, stderr=subprocess.STDOUT)
            top = psutil.Process(proc.pid)
            while proc.poll() is None:
                _sample(top, cpu)
                time.sleep(interval_s)
        wall = time.perf_counter() - t0
        by_role: dict[str, float] = {}
        for role, c in cpu.values():
            by_role[role] = round(by_role.get(role, 0.0) + c, 2)
        row: dict[str, Any] = {"rc": proc.returncode, "wall_s": round(wall, 2),
                               "cpu_s": round(sum(c for _, c in cpu.values()), 2),
                               "cpu_by_role": by_role}
        db = Path(d) / "mlflow.db"
        if db.is_file():
            con = sqlite3.connect(db)
            try:
                row["runs"] = dict(con.execute(
                    "SELECT status, count(*) FROM runs GROUP BY status").fetchall())
            finally:
                con.close()
        if proc.returncode != 0:
            row["log_tail"] = (Path(d) / "sweep.log").read_text()[-2000:]
    return row


def _sample(top: Any, cpu: dict[int, tuple[str, float]]) -> None:
    """Each process of ``top``'s tree into ``cpu``: pid -> (role, the most CPU seen)."""
    import psutil

    try:
        procs = [top, *top.children(recursive=True)]
    except psutil.Error:
        return
    for p in procs:
        try:
            t = p.cpu_times()
            line = " ".join(p.cmdline())
        except psutil.Error:  # it ended meanwhile
            continue
        was_role, was = cpu.get(p.pid, ("other", 0.0))
        # an exiting process's command line reads empty: it keeps the role it had
        role = _role(line) if line else was_role
        cpu[p.pid] = (role, max(t.user + t.system, was))


def _role(line: str) -> str:
    """A process's :data:`SWEEP_ROLES` role from its command line (the first key in it)."""
    return next((r for k, r in SWEEP_ROLES.items() if k in line), "other")


def _sweep_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench sweep")
    p.add_argument("--pairs", type=int, default=2)
    p.add_argument("--experiment", default="paper")
    p.add_argument("overrides", nargs="*")
    a = p.parse_args(argv)
    rows = sweep_cost(a.pairs, a.experiment, a.overrides)
    for r in rows:
        print(json.dumps(r), flush=True)
    sweeps = [r for r in rows if "mode" in r]
    bad = [r for r in sweeps if r["rc"] != 0
           or (r["mode"] == "mlflow" and set(r.get("runs", {})) != {"FINISHED"})]
    if bad:
        print(f"error: bench sweep: {len(bad)} of {len(sweeps)} sweeps failed or left runs "
              "not FINISHED (their rows above); not a measurement", file=sys.stderr)
        raise SystemExit(1)


def _tracking_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench tracking")
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--uri", default=None,
                   help="store to log to (default: a fresh SQLite file, removed after)")
    p.add_argument("overrides", nargs="*")
    a = p.parse_args(argv)
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="hcnm-bench-") as d:
        uri = a.uri or f"sqlite:///{Path(d) / 'mlflow.db'}"
        os.chdir(d)  # MLflow puts a new experiment's artifacts in ./mlruns
        try:
            rows = tracking_cost(a.repeats, uri, extra=a.overrides)
        finally:
            os.chdir(here)
    for r in rows:
        print(json.dumps(r), flush=True)


def _startup_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench startup")
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--scene", default="mixed")
    a = p.parse_args(argv)
    for r in startup_cost(a.repeats, a.scene):
        print(json.dumps(r), flush=True)


def _speed_main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench")
    p.add_argument("--ticks", type=int, default=100_000)
    p.add_argument("--scenes", nargs="+", default=[*SCENES, "scaled"], help="scene names (env=<name>) or paths to scene files (path/to/scene.yaml)")
    p.add_argument("--learners", nargs="*", default=list(LEARNERS),
                   help="also time whole learning rounds of these learners in mixed")
    p.add_argument("--engines", nargs="+", default=list(ENGINES),
                   help="engines to time side by side (sim.engine); the ratio is printed")
    p.add_argument("--repeats", type=int, default=3, help="passes timed; the fastest is kept")
    p.add_argument("--rounds", type=int, default=5, help="learning rounds timed per seed")
    p.add_argument("--seeds", type=int, default=4, help="seeds of the learning rounds")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    rows = []
    for sc in a.scenes:
        n = a.ticks if sc != "scaled" else max(a.ticks // 5, 1000)
        rows += _beside([engine_speed(sc, n, engine=e, repeats=a.repeats)
                         for e in a.engines])
    for le in a.learners:
        rows += _beside([learner_speed(le, rounds=a.rounds, seeds=a.seeds,
                                       repeats=a.repeats, engine=e) for e in a.engines])
    for r in rows:
        if a.json:
            print(json.dumps(r))
        else:
            extra = (f" {r['decisions_per_s']:>9,.0f} decisions/s"
                     if "decisions_per_s" in r else "")
            ratio = f"  x{r['vs_ticks']:.2f} vs ticks" if "vs_ticks" in r else ""
            print(f"{r['scenario']:>12} {r['engine']:>6} {r['ticks']:>8} ticks "
                  f"{r['seconds']:>8.3f} s {r['ticks_per_s']:>10,.0f} ticks/s{extra}{ratio}")


def _beside(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The same scenario on several engines: each row gets its speed over the per-tick
    reference's (``vs_ticks``), measured in this run."""
    ref = next((r for r in rows if r["engine"] == "ticks"), None)
    for r in rows:
        if ref is not None and r is not ref:
            r["vs_ticks"] = round(r["ticks_per_s"] / ref["ticks_per_s"], 2)
    return rows


if __name__ == "__main__":
    main()
