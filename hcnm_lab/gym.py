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
except ModuleNotFoundError as e:  # an optional extra: say how to get it
    raise ModuleNotFoundError(
        "hcnm_lab.gym needs gymnasium: pip install 'hcnm-lab[gym]'", name=e.name) from e

from hcnm_lab.errors import UnknownNameError, UserError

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
    from hcnm_lab.plugins import load_plugins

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
            from hcnm_lab.registry import ROBOTS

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


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once per process)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="hcnm_lab.gym:NavEnv")


register()
