"""A Gymnasium door: ``hcnm_lab/Nav-v0`` over the same engine and scenario configs.

``import hcnm_lab.gym`` registers the id; ``gymnasium.make("hcnm_lab/Nav-v0",
scene="mixed")`` (or ``gymnasium.make("hcnm_lab.gym:hcnm_lab/Nav-v0", ...)``, which imports
this module itself) builds one scene from the app's config groups, plugins included.

* Observation, ``observation="discrete"``: the sub-task the rule set chooses (Sec. 4.1.2)
  and that sub-task's discrete state (S1, S2 or S3, Eqs. 20-24) as one ``Discrete``
  index, ``offset[sub-task] + state`` (:meth:`NavEnv.decode` inverts it).
  ``observation="raw"``: the sensor readings as a ``Box`` of 10 floats: static clearance
  left, front, right; dynamic clearance left, front, right (m); target distance (m);
  theta; theta_d (rad, 0 when no mover is in range); 1 when a mover is in range, else 0.
* Action: ``Discrete(n)`` over the distinct leaf behaviours of the behaviour table (the
  single CNM's action set, Sec. 4.2.2); :attr:`NavEnv.behaviours` names them.
* Reward: the reinforcement HCNM learns from, delta = phi(t) - phi(t+1) (Eq. 5,
  docs/model.md §4) with the error of the sub-task chosen for the observation; phi(t+1) is 1 on
  a collision and 0 on arrival.
* ``terminated`` on arrival; ``truncated`` at the round's time limit
  (``sim.round_time_limit_s``). A collision does not end the episode (docs/model.md §1).
* Randomness only through ``reset(seed=...)``: the robot's generator is drawn from the
  env's ``np_random`` (the config's ``seed`` key is not used).
* ``gymnasium.make_vec(ENV_ID, num_envs=N, ...)``: :class:`NavVectorEnv`, N copies stepped
  in one compiled call (``vectorization_mode="sync"`` or ``"async"``: Gymnasium's own).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ModuleNotFoundError as e:  # an optional extra: say how to get it
    raise ModuleNotFoundError(
        "hcnm_lab.gym needs gymnasium: pip install 'hcnm-lab[gym]'", name=e.name) from e

from hcnm_lab.core.errors import UnknownNameError, UserError
from hcnm_lab.engine import kernels
from hcnm_lab.sensing.states import SUBTASKS

ENV_ID = "hcnm_lab/Nav-v0"
OBSERVATIONS = ("discrete", "raw")
RAW_FIELDS = ("static_left", "static_front", "static_right", "dynamic_left",
              "dynamic_front", "dynamic_right", "d_target", "theta", "theta_d",
              "mover_in_range")


def scene_names() -> list[str]:
    """The options of the ``env`` config group (the app's and installed plugins')."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from hcnm_lab.config.composition import CONF_DIR
    from hcnm_lab.config.plugins import load_plugins

    load_plugins()
    if GlobalHydra.instance().is_initialized():
        return sorted(GlobalHydra.instance().config_loader().get_group_options("env"))
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return sorted(GlobalHydra.instance().config_loader().get_group_options("env"))


class Observer:
    """What an agent sees of a :class:`~hcnm_lab.sensing.states.Perception` (the module
    docstring's two observations): :attr:`space`, and the encoding (call it).

    Args:
        mode: ``discrete`` or ``raw``.
        space: The state space (its sub-task spaces' sizes make the ``Discrete`` index).
        body_radius: The robot's radius (m): clearances go down to minus it.
        sensor_range: Clearances go up to it (m).
        mover_extent: The largest mover's extent (m): dynamic clearances go down to
            minus it and the body radius.
        diagonal: The scene's diagonal (m), the largest target distance; the ``Box``'s
            bounds are unbounded where an argument is None (the readings are then not
            clipped).
    """

    def __init__(self, mode: str, space: Any, body_radius: float | None = None,
                 sensor_range: float | None = None, mover_extent: float | None = None,
                 diagonal: float | None = None):
        from hcnm_lab.sensing.states import SUBTASKS

        if mode not in OBSERVATIONS:
            raise UserError(f"observation: must be one of {', '.join(OBSERVATIONS)}; "
                            f"got {mode!r}")
        self.mode = mode
        self.names = SUBTASKS
        sizes = [space.size(name) for name in SUBTASKS]
        #: Where each sub-task's states begin in the ``Discrete`` index.
        self.offsets = tuple(int(x) for x in np.cumsum([0, *sizes[:-1]]))
        if mode == "discrete":
            self.space = spaces.Discrete(int(sum(sizes)))
            self.clip = False
            return
        inf = math.inf
        r = inf if body_radius is None else body_radius
        rng = inf if sensor_range is None else sensor_range
        big = inf if mover_extent is None else mover_extent
        diag = inf if diagonal is None else diagonal
        low = np.array([-r] * 3 + [-(r + big)] * 3 + [0.0, -math.pi, -math.pi, 0.0])
        high = np.array([rng] * 6 + [diag, math.pi, math.pi, 1.0])
        self.space = spaces.Box(low.astype(np.float32), high.astype(np.float32),
                                dtype=np.float32)
        self.clip = bool(np.isfinite(low).all() and np.isfinite(high).all())

    def __call__(self, p: Any) -> int | np.ndarray:
        """The observation of perception ``p``."""
        if self.mode == "discrete":
            return int(self.offsets[p.subtask] + p.states[self.names[p.subtask]])
        r = p.readings
        td = 0.0 if r.theta_d is None else r.theta_d
        v = np.array([*r.static, *r.dynamic, r.d_target, r.theta, td,
                      float(r.theta_d is not None)], dtype=np.float32)
        return self._bounded(v)

    def raw_rows(self, out: np.ndarray, d_target: np.ndarray) -> np.ndarray:
        """The ``raw`` observations of many readings at once: ``out`` (n, 10) as the
        sensor kernel writes them (theta_d NaN with no mover in range), ``d_target`` (n,)."""
        v = np.empty((out.shape[0], 10))
        v[:, :6], v[:, 6], v[:, 7] = out[:, :6], d_target, out[:, 6]
        seen = out[:, 7] == out[:, 7]
        v[:, 8], v[:, 9] = np.where(seen, out[:, 7], 0.0), seen
        return self._bounded(v.astype(np.float32))

    def _bounded(self, v: np.ndarray) -> np.ndarray:
        return np.clip(v, self.space.low, self.space.high) if self.clip else v


class NavEnv(gymnasium.Env):
    """One scene of HCNM Lab as a Gymnasium environment (see the module docstring).

    Args:
        scene: An ``env`` config option, e.g. ``mixed`` or a plugin's ``fishpond``.
        observation: ``discrete`` or ``raw``.
        overrides: More Hydra overrides, e.g. ``["robot=fish", "subtasks=pond"]``.
        cfg: A composed config to use instead of composing one (then ``scene`` and
            ``overrides`` are ignored).
        record: Keep the per-tick trajectory (:meth:`trajectory`).
        render_mode: Only ``None``: the env does not render.

    Raises:
        UserError: Unknown scene or observation, or an invalid config (one line).
    """

    metadata = {"render_modes": []}

    def __init__(self, scene: str = "mixed", observation: str = "discrete",
                 overrides: Sequence[str] = (), cfg: Any = None, record: bool = False,
                 render_mode: str | None = None):
        from hcnm_lab.config.assemble import assemble
        from hcnm_lab.learning.hierarchy import build_hierarchy

        if observation not in OBSERVATIONS:
            raise UserError(f"observation: must be one of {', '.join(OBSERVATIONS)}; "
                            f"got {observation!r}")
        if render_mode is not None:
            raise UserError(f"render_mode: NavEnv does not render; got {render_mode!r}")
        if cfg is None:
            known = scene_names()
            if scene not in known:
                close = difflib.get_close_matches(str(scene), known, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise UnknownNameError(f"unknown scene {scene!r}{hint}; known: "
                                       f"{', '.join(known)}")
        chosen = [f"env={scene}", *overrides] if cfg is None else []  # cfg: as given
        s, self.world = assemble(chosen, cfg=cfg, record=record, path_ratio=False)
        self.settings = s
        self.engine = self.world.engine
        self.orientation = self.world.learner.orient
        self.render_mode = render_mode
        self.observation_mode = observation
        single = build_hierarchy(s.behaviours.subtasks, self.world.space, "single", True)
        #: The leaf behaviours, indexed by action.
        self.behaviours = list(single.nodes[0].leaves)
        self.action_space = spaces.Discrete(len(self.behaviours))
        eng = self.engine
        big = max([d.extent for d in eng.scene.dynamic], default=0.0)
        self.observer = Observer(observation, self.world.space, eng.robot.body_radius,
                                 s.subtasks.sensor_range, big,
                                 math.hypot(eng.scene.width, eng.scene.height))
        self.observation_space = self.observer.space
        self.offsets = self.observer.offsets
        self._sim = None
        self._obs = None
        self._done = True

    # -- the Gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a round: robot at the start pose, movers at their initial states."""
        super().reset(seed=seed)
        if seed is not None or self._sim is None:
            from hcnm_lab.core.registry import ROBOTS

            s = self.settings
            robot_rng = np.random.default_rng(int(self.np_random.integers(2**63 - 1)))
            self.engine.robot = ROBOTS.get(s.robot.name).obj(s.robot, s.sim.dt, robot_rng)
        self._sim = self.engine.reset()
        self._obs = self.world.perceive()
        self._done = False
        return self._encode(self._obs), self._info(self._obs)

    def step(self, action):
        """Execute one leaf behaviour until it ends (several ticks; an SMDP step)."""
        if self._done:
            raise RuntimeError("NavEnv.step: the episode is over (or never began); call reset()")
        if not self.action_space.contains(action):
            raise ValueError(f"NavEnv.step: action must be an int in [0, "
                             f"{self.action_space.n}); got {action!r}")
        leaf = self.behaviours[int(action)]
        obs, orient = self._obs, self.orientation
        e0 = orient.error(obs.subtask, obs.readings)
        ev = self.engine.execute(leaf.command(self.world.stand_still_ticks))
        self._sim.run(until=ev)
        out = ev.value
        nxt = self.world.perceive()
        reward = orient.reinforcement(obs.subtask, orient.phi(e0), e0, out, nxt.readings,
                                      out.ticks * self.engine.dt)
        terminated = bool(out.arrived)
        truncated = bool(out.timed_out and not out.arrived)
        self._done = terminated or truncated
        self._obs = nxt
        info = self._info(nxt)
        info.update(behaviour=leaf.name, ticks=out.ticks, collided=out.collided,
                    obstacle=out.obstacle)
        return self._encode(nxt), float(reward), terminated, truncated, info

    # -- helpers -----------------------------------------------------------------------
    def decode(self, index: int) -> tuple[str, int]:
        """A ``discrete`` observation as (sub-task name, that sub-task's state)."""
        from hcnm_lab.sensing.states import SUBTASKS

        for k in range(len(self.offsets) - 1, -1, -1):
            if index >= self.offsets[k]:
                return SUBTASKS[k], int(index - self.offsets[k])
        raise ValueError(f"NavEnv.decode: {index!r} is not an observation")

    def trajectory(self) -> np.ndarray:
        """The round's (n, 6) trajectory (empty unless built with ``record=True``)."""
        return self.engine.trajectory()

    def _encode(self, p):
        return self.observer(p)

    def _info(self, p) -> dict[str, Any]:
        from hcnm_lab.sensing.states import SUBTASKS

        eng = self.engine
        return {"subtask": SUBTASKS[p.subtask], "sim_time_s": eng.sim_time,
                "collisions": eng.collisions, "x": eng.state.x, "y": eng.state.y,
                "heading": eng.state.heading}


class NavVectorEnv(VectorEnv):
    """``num_envs`` copies of one scene stepped together: what ``gymnasium.make_vec(
    "hcnm_lab/Nav-v0", num_envs=N, ...)`` builds (its vector entry point; ``sync`` and
    ``async`` give Gymnasium's own). Each copy is a :class:`NavEnv` with the keyword
    arguments given; a step plays every copy's behaviour in one compiled call
    (:mod:`hcnm_lab.sensing.batch`) and returns what the copies' own steps would, the
    rewards to the last few bits (that module's docstring). A copy that ended resets on
    its next step, whose action it ignores (Gymnasium's ``NEXT_STEP`` autoreset).

    Stepped in Python, one copy after the other, when the compiled call cannot play the
    scene (a robot with its own motion, ``sim.engine=ticks``, ``record=True``,
    ``subtasks.danger=course``, a sensor narrowed by an STRtree): :attr:`batched` says
    which.

    ``infos`` of a step, as Gymnasium's vector envs give them (an array a key, and a
    mask ``_key`` of the copies it holds): ``ticks`` and ``collided`` of each copy's
    behaviour (masks: the copies that played one), and ``sim_time_s``, ``collisions``
    and ``subtask`` after it; the unbatched path gives every key of :class:`NavEnv`'s
    infos.

    Args:
        num_envs: How many copies.
        scene, observation, overrides, cfg, record, render_mode: Each copy's
            :class:`NavEnv` arguments.
        batched: False steps the copies one after the other in Python even where the
            compiled call could play them (a reference for the batched path).

    Raises:
        UserError: ``num_envs`` below 1, or a copy's :class:`NavEnv` error (one line).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, scene: str = "mixed",
                 observation: str = "discrete", overrides: Sequence[str] = (),
                 cfg: Any = None, record: bool = False, render_mode: str | None = None,
                 batched: bool = True):
        if int(num_envs) < 1:
            raise UserError(f"num_envs: must be at least 1; got {num_envs!r}")
        self.num_envs = n = int(num_envs)
        self.envs = [NavEnv(scene, observation, overrides, cfg, record, render_mode)
                     for _ in range(n)]
        first = self.envs[0]
        self.render_mode = render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, n)
        self.action_space = batch_space(first.action_space, n)
        self._autoreset = np.zeros(n, dtype=bool)
        self._all = np.ones(n, dtype=bool)
        self._all.flags.writeable = False
        self._last: list[Any] = [None] * n  # the unbatched path's observations
        self._raw = first.observer.mode == "raw"
        self._orient = None if not batched else self._orientation_numbers(first)
        #: Every step plays in one compiled call (else: copy by copy in Python).
        self.batched = self._orient is not None and not record and all(
            self._same_scene(first.engine, e.engine) for e in self.envs[1:])
        if self.batched:
            self._arrays(first)

    # -- the batched path's set-up ------------------------------------------------------
    @staticmethod
    def _orientation_numbers(env: NavEnv) -> np.ndarray | None:
        """:data:`hcnm_lab.sensing.batch.ORIENTATION` for ``env``, or None when the
        compiled call cannot play it."""
        from hcnm_lab.sensing.batch import ORIENTATION
        from hcnm_lab.sensing.kernels import play_and_read

        eng, o = env.engine, env.orientation
        space = env.world.space
        # the engine reads with play_and_read only when World gave it the sensor's fused
        # arguments (an events engine, no STRtree); danger: heading grades in the kernel
        if (eng.reader is not play_and_read or space.danger_mode != "heading"
                or o.danger != space.danger or not eng.play_compiles()):
            return None
        gx, gy = eng.scene.goal
        values = {**{k: getattr(o, k) for k in ORIENTATION[:9]}, "theta_ds": space.theta_ds,
                  "dt": eng.dt, "gx": gx, "gy": gy, "target_near": space.target_near}
        return np.array([float(values[k]) for k in ORIENTATION])

    @staticmethod
    def _same_scene(a: Any, b: Any) -> bool:
        """Two copies' engines play the same scene (the compiled call's shared arrays)."""
        ta, tb = a.kernel_args()[:-1], b.kernel_args()[:-1]
        return all(x.shape == y.shape and np.array_equal(x, y)
                   for x, y in zip(ta, tb, strict=True))

    def _arrays(self, first: NavEnv) -> None:
        n = self.num_envs
        cmds = [leaf.command(first.world.stand_still_ticks) for leaf in first.behaviours]
        self._cmds = np.array([(c.turn, c.advance, float(c.wait_ticks)) for c in cmds])
        self._shared = first.engine.kernel_args()[:-1]  # the copies share all but the output
        self._levels = first.world.space.levels()
        self._traj = np.zeros((0, 6))
        self._st = np.zeros((n, 13))
        self._before = np.zeros(13)
        self._t = np.zeros(n, dtype=np.int64)
        self._rows = np.zeros(n, dtype=np.int64)
        self._decision = np.zeros(n, dtype=np.int64)
        self._codes = np.zeros(n, dtype=np.int64)
        self._timed_out = np.zeros(n, dtype=bool)
        self._out = np.zeros((n, 10))
        self._dist = np.zeros(n)
        self._kind = np.zeros(n, dtype=np.int64)
        self._e0 = np.zeros(n)
        self._obs = np.zeros(n, dtype=np.int64)
        self._reward = np.zeros(n)
        self._terminated = np.zeros(n, dtype=bool)
        self._truncated = np.zeros(n, dtype=bool)
        self._ticks = np.zeros(n, dtype=np.int64)
        self._collided = np.zeros(n, dtype=bool)
        self._sim_time = np.zeros(n)
        self._collisions = np.zeros(n, dtype=np.int64)
        self._which = np.zeros(n, dtype=np.int64)
        self._resets = np.zeros(n, dtype=np.int64)
        space = first.world.space
        # kernels.discretize's codes: three static sectors, three dynamic (2 grades), the
        # danger bit and theta; a key is a code and the target's near bit
        keys = 2 * (space.static_levels ** 3) * 8 * 2 * space.n_theta
        self._table_obs = np.full(keys, -1, dtype=np.int64)
        self._table_kind = np.full(keys, -1, dtype=np.int64)

    # -- the Gymnasium vector API -------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None):
        """Reset every copy (``seed``: an int seeds copy i with ``seed + i``, as
        Gymnasium's own vector envs do; or one seed per copy)."""
        n = self.num_envs
        seeds = ([None] * n if seed is None else [seed + i for i in range(n)]
                 if isinstance(seed, int) else list(seed))
        if len(seeds) != n:
            raise ValueError(f"NavVectorEnv.reset: {len(seeds)} seeds for {n} envs")
        infos = [self._reset(i, seeds[i], options) for i in range(n)]
        self._autoreset[:] = False
        return self._observations(), self._merge(infos)

    def step(self, actions):
        """Play one behaviour in every copy (a copy that ended resets instead)."""
        from hcnm_lab.sensing.batch import grade_many, play_many

        acts = np.asarray(actions, dtype=np.int64).reshape(-1)
        if acts.shape[0] != self.num_envs:
            raise self._bad_actions(actions)
        if not self.batched:
            return self._step_each(acts)
        skip = self._autoreset  # the copies whose episode ended: they reset
        deferred = play_many(skip, acts, self._cmds, self._st, self._t, self._rows,
                             self._decision, self._codes, self._timed_out, self._before,
                             self._traj, *self._shared, self._out)
        if deferred < 0:  # an action out of range: nothing was played
            raise self._bad_actions(actions)
        if deferred:
            for i in np.flatnonzero(~skip & (self._codes == kernels.DEFER)).tolist():
                self._replay(i, int(acts[i]))
        played = ~skip
        missing, resets = grade_many(
            skip, self._codes, self._timed_out, self._st, self._t, self._out, self._orient,
            self._table_obs, self._table_kind, self._dist, self._kind, self._e0, self._obs,
            self._reward, self._terminated, self._truncated, self._ticks, self._collided,
            self._sim_time, self._collisions, self._which, self._resets)
        if missing:
            self._learn_keys(missing)
        for i in self._resets[:resets].tolist():
            self._reset(i, None, None)
        infos = {"ticks": self._ticks.copy(), "_ticks": played,
                 "collided": self._collided.copy(), "_collided": played,
                 "sim_time_s": self._sim_time.copy(), "_sim_time_s": self._all,
                 "collisions": self._collisions.copy(), "_collisions": self._all,
                 "subtask": _SUBTASK_NAMES[self._kind], "_subtask": self._all}
        return (self._observations(), self._reward.copy(), self._terminated.copy(),
                self._truncated.copy(), infos)

    # -- helpers ------------------------------------------------------------------------
    def _bad_actions(self, actions: Any) -> ValueError:
        return ValueError(f"NavVectorEnv.step: actions must be {self.num_envs} ints in "
                          f"[0, {self.single_action_space.n}); got {actions!r}")

    def _reset(self, i: int, seed: int | None, options: dict | None) -> dict:
        """Reset copy ``i``; on the batched path, load its state into the arrays."""
        env = self.envs[i]
        obs, info = env.reset(seed=seed, options=options)
        if not self.batched:
            self._autoreset[i] = False
            self._last[i] = obs
            return info
        eng = env.engine
        eng.pack(self._st[i])
        self._t[i], self._rows[i], self._decision[i] = eng.tick, eng.rows, eng.decision
        self._sim_time[i], self._collisions[i] = eng.sim_time, eng.collisions
        self._load_reading(i, env._obs.readings)
        self._observe([i])
        return info

    def _load_reading(self, i: int, r: Any) -> None:
        """Copy ``i``'s reading row from Readings ``r`` (what the kernel would write)."""
        from hcnm_lab.sensing.kernels import discretize

        o = self._out[i]
        o[0:3], o[3:6] = r.static, r.dynamic
        o[6], o[7] = r.theta, math.nan if r.theta_d is None else r.theta_d
        o[9] = discretize(o, self._levels)

    def _observe(self, which: Sequence[int]) -> None:
        """Observation, sub-task and error of copies ``which`` from their readings."""
        self._which[:len(which)] = which
        missing = self._observe_first(len(which))
        if missing:
            self._learn_keys(missing)

    def _observe_first(self, n: int) -> int:
        """:func:`~hcnm_lab.sensing.batch.observe_many` of copies ``_which[:n]``: how many
        keys it did not know (those copies moved to the front of ``_which``)."""
        from hcnm_lab.sensing.batch import observe_many

        return observe_many(self._which, n, self._st, self._out, self._orient,
                            self._table_obs, self._table_kind, self._dist, self._kind,
                            self._e0, self._obs)

    def _learn_keys(self, missing: int) -> None:
        """Put the keys of copies ``_which[:missing]`` in the table (their perception in
        Python, once per key), then observe them."""
        import dataclasses

        for i in self._which[:missing].tolist():
            env = self.envs[i]
            eng, world = env.engine, env.world
            x, y, h = self._st[i, :3].tolist()
            r = world.sensor.readings(self._out[i].tolist(), x, y, h,
                                      min(int(self._t[i]), eng.limit_ticks), eng.tracks,
                                      eng.dyn_speed)
            code = self._out[i, 9]
            p = world.space.perceive_coded(dataclasses.replace(r, d_target=self._dist[i]),
                                           code)
            key = int(code) * 2 + int(self._dist[i] <= self._orient[13])
            self._table_obs[key] = env.offsets[p.subtask] + p.states[SUBTASKS[p.subtask]]
            self._table_kind[key] = p.subtask
        if self._observe_first(missing):
            raise RuntimeError("NavVectorEnv: a key put in the observation table is missing")

    def _replay(self, i: int, action: int) -> None:
        """Copy ``i``'s behaviour played by its own engine (the compiled call left it at
        a tick that needs shapely): its state and reading back into the arrays."""
        env = self.envs[i]
        eng, world = env.engine, env.world
        eng.unpack(self._st[i])
        eng.decision = int(self._decision[i])
        eng.begin(env.behaviours[action].command(world.stand_still_ticks))
        out, end = eng.play(int(self._t[i]))
        eng.pack(self._st[i])
        self._t[i], self._decision[i] = end, eng.decision
        self._codes[i] = (kernels.ARRIVED if out.arrived
                          else _CODE[out.obstacle] if out.collided
                          else kernels.TIMED_OUT if out.timed_out else kernels.DONE)
        self._timed_out[i] = out.timed_out
        s = eng.state
        r = world.sensor.read_row(s.x, s.y, s.heading, min(end, eng.limit_ticks),
                                  eng.tracks, eng.dyn_moving, eng.dyn_speed)
        self._load_reading(i, r)

    def _observations(self) -> np.ndarray:
        if not self.batched:
            return np.stack(self._last) if self._raw else np.array(self._last)
        if not self._raw:
            return self._obs.copy()
        return self.envs[0].observer.raw_rows(self._out, self._dist)

    def _step_each(self, actions: np.ndarray):
        """The unbatched path: each copy's own step, or its reset after it ended."""
        n = self.num_envs
        rewards, term, trunc = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        infos = []
        for i, env in enumerate(self.envs):
            if self._autoreset[i]:
                infos.append(self._reset(i, None, None))
                continue
            self._last[i], rewards[i], term[i], trunc[i], info = env.step(int(actions[i]))
            infos.append(info)
        self._autoreset = term | trunc
        return self._observations(), rewards, term, trunc, self._merge(infos)

    def _merge(self, infos: list[dict]) -> dict:
        """Per-copy info dicts as Gymnasium's vector infos (an array and a mask a key)."""
        merged: dict[str, Any] = {}
        for i, info in enumerate(infos):
            merged = self._add_info(merged, info, i)
        return merged


_SUBTASK_NAMES = np.array(SUBTASKS)
#: The compiled call's outcome of a collision, by obstacle.
_CODE = {"static": kernels.STATIC, "dynamic": kernels.DYNAMIC}


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once per process)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="hcnm_lab.gym:NavEnv",
                           vector_entry_point="hcnm_lab.gym:NavVectorEnv")


register()
