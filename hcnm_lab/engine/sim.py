"""The simpy engine: integer ticks, behaviours as events.

Time runs in integer ticks (1 tick = ``dt`` s). A controller process asks
:meth:`Engine.execute` for a behaviour and waits on the event it returns, whose value is
the :class:`Outcome`. What a tick does is :meth:`Engine._tick`: move the robot by its
running command, check collision (clearance < d_s against static obstacles, walls and
movers on their precomputed tracks) and arrival, and end the behaviour when it collides,
arrives, runs out of time or finishes.

Two engines play those ticks (``sim.engine``):

* ``events`` (the default) plays a whole behaviour when it starts, in the compiled
  kernel :func:`hcnm_lab.engine.kernels.run_disk` for the disk robot (a robot that
  overrides the motion runs :meth:`Engine._tick` in a loop), and schedules one simpy
  event at the tick where it ends. Given a reader (:meth:`Engine.read_after`; the run's
  :class:`~hcnm_lab.runner.World` gives it the sensor's), the same call reads the sensor
  where the behaviour ends. Nothing is decided between a decision and the end of
  its behaviour, so this is exact: the same ticks, poses and collisions.
* ``ticks`` (the reference) is one simpy process that yields a timeout every tick and
  calls :meth:`Engine._tick`. A test holds the two equal, bit for bit.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np
import simpy

from hcnm_lab.engine import kernels
from hcnm_lab.engine.robots import Command, DiskRobot, RobotState
from hcnm_lab.engine.world import Scene

#: ``sim.engine`` choices.
ENGINES = ("events", "ticks")
#: What a robot must not override for the compiled kernel to play it.
_DISK_MOTION = ("begin", "step", "recover", "bodies")
_CODES = {"static": kernels.STATIC, "dynamic": kernels.DYNAMIC}
#: kernels.run_disk's state array, written and read as C doubles (a third of the time
#: NumPy takes to fill 13 items from Python numbers; the same values)
_STATE = struct.Struct("13d")
_OBSTACLE = {kernels.STATIC: "static", kernels.DYNAMIC: "dynamic"}


@dataclass(slots=True)
class Outcome:
    """How a behaviour ended.

    Attributes:
        ticks: Ticks it ran.
        collided: It was interrupted by a collision (the robot was put back).
        arrived: The robot reached the goal.
        timed_out: The round's time limit cut it short.
        obstacle: ``static`` or ``dynamic`` for a collision, else ``""``.
        ended: The collision ended the round (``sim.recovery=end``).
    """

    ticks: int
    collided: bool = False
    arrived: bool = False
    timed_out: bool = False
    obstacle: str = ""
    ended: bool = False


#: ``sim.recovery``: where a collision leaves the robot, and whether the round goes on
#: (docs/choices.md). ``wait_clear`` and ``restore`` put it back where the behaviour
#: began; ``stop`` leaves it at its pose of the last tick free of contact; ``end`` ends
#: the round at the contact, a failed round (the fish's rule in the paper).
RECOVERIES = ("wait_clear", "restore", "stop", "end")
#: Where run_disk puts the robot after a collision, by recovery (kernels.CONSTS'
#: ``recover_to``): the behaviour's start, the last free tick's pose, or where it touched.
_RECOVER_TO = {"wait_clear": 0.0, "restore": 0.0, "stop": 1.0, "end": 2.0}
#: The recoveries that wait, in place, while a mover still overlaps the robot.
_WAITING = ("wait_clear", "stop")


class Engine:
    """Steps one scene for one robot; :meth:`reset` starts a round.

    Args:
        scene: The scene.
        robot: The robot model.
        dt: Seconds per tick.
        round_time_limit_s: The round ends at this simulated time.
        record: Keep the per-tick trajectory (for artifacts and metrics).
        recovery: After a collision the robot is put back where the behaviour started
            (docs/model.md §1). With ``wait_clear`` it then waits there while a mover still
            overlaps it, and the behaviour ends (one collision) once it is free; with
            ``restore`` the behaviour ends at once, so a mover passing over the restored
            position interrupts every following behaviour on its first tick, each
            counted as a collision (about 60 for one pass at 0.2 m/s). ``stop`` leaves
            it at its pose of the last tick free of contact (the heading it had turned
            to), waiting there as ``wait_clear`` does; ``end`` ends the round at the
            contact (:data:`RECOVERIES`).
        engine: ``events`` (a behaviour is one scheduled event) or ``ticks`` (the
            per-tick reference); see the module docstring.
    """

    def __init__(self, scene: Scene, robot: DiskRobot, dt: float,
                 round_time_limit_s: float, record: bool = True,
                 recovery: str = "wait_clear", engine: str = "events"):
        if recovery not in RECOVERIES:
            raise ValueError(f"sim.recovery: must be one of {', '.join(RECOVERIES)}; "
                             f"got {recovery!r}")
        if engine not in ENGINES:
            raise ValueError(f"sim.engine: must be one of {', '.join(ENGINES)}; got {engine!r}")
        self.recovery = recovery
        self.engine = engine
        self.scene = scene
        self.robot = robot
        self.dt = float(dt)
        self.limit_ticks = int(round(round_time_limit_s / dt))
        self.inflate = robot.body_radius + robot.d_s
        self.field = scene.field(self.inflate)
        self.dyn_pos, self.dyn_head, self.dyn_speed = scene.dynamic_motion(self.limit_ticks,
                                                                           self.dt)
        self.dyn_x = np.ascontiguousarray(self.dyn_pos[:, :, 0])
        self.dyn_y = np.ascontiguousarray(self.dyn_pos[:, :, 1])
        self.dyn_head = np.ascontiguousarray(self.dyn_head)  # as the sensor kernel takes it
        # a disk: (radius + inflate)^2; a polygon: (its extent + inflate)^2, the bound
        # kernels.touching tests before the polygon itself
        self.dyn_reach2 = np.array([(d.extent + self.inflate) ** 2 for d in scene.dynamic])
        spans, verts = scene.mover_bodies()
        #: the movers per tick: x, y, heading (ticks, m, 3), as kernels.touching and the
        #: sensor (:meth:`hcnm_lab.sensing.sensor.Sensor.read_row`) take them
        self.tracks = np.ascontiguousarray(np.stack([self.dyn_x, self.dyn_y, self.dyn_head],
                                                    axis=-1))
        #: kernels.touching's movers: the tracks; per mover reach2 and body
        self.dyn_movers = (self.tracks, np.column_stack([self.dyn_reach2, spans]), verts,
                           self.inflate ** 2)
        self.dyn_moving = np.array([d.speed > 0 for d in scene.dynamic], dtype=bool)
        self.has_dynamic = len(scene.dynamic) > 0
        self.record = record
        self.traj = np.zeros((self.limit_ticks + 2 if record else 0, 6))
        self.rows = 0
        self._st = np.zeros(13)
        if engine == "events":
            self.field.grid()  # built now (once per field), not in a round's first call
        self._kernel_robot: DiskRobot | None = None  # the robot _kernel_ok was found for
        self._kernel_ok = False
        #: run_disk's constants (kernels.CONSTS), set for the robot by _compiled
        self._consts = np.zeros(len(kernels.CONSTS))
        #: the compiled call that plays a behaviour, and what it takes after run_disk's
        #: arguments (:meth:`read_after`)
        self._play_fn, self._after = kernels.run_disk, ()
        #: the call's arguments after the trajectory's, built at its first call
        self._tail: tuple | None = None
        #: the decision, tick and pose (x, y, heading) where the reader of
        #: :meth:`read_after` last read (:meth:`was_read`)
        self._read_at: tuple[int, int, float, float, float] | None = None
        #: Ticks the compiled kernel handed to the Python path (a point within
        #: ``kernels.NEAR`` of a free-region edge's line), over the engine's life.
        self.deferred = 0
        self.env: simpy.Environment | None = None

    # -- a round -------------------------------------------------------------------
    def reset(self) -> simpy.Environment:
        """A fresh clock at tick 0 with the robot at the start pose."""
        self.env = simpy.Environment()
        x, y, h = self.scene.start
        self.state = RobotState(x, y, h)
        self.collisions = 0
        self.collisions_dynamic = 0
        self.path_length = 0.0
        self.arrived = False
        self.timed_out = False
        self.ended = False  # a collision ended the round (sim.recovery=end)
        self.decision = -1
        self._cmd_start = (x, y)
        self._cmd_ticks = 0
        self._waiting: Outcome | None = None
        self._event: simpy.Event | None = None
        self._read_at = None
        self.rows = 0
        self._row(0, False)
        if self.engine == "ticks":
            self.env.process(self._physics())
        return self.env

    @property
    def tick(self) -> int:
        """The current tick."""
        return int(self.env.now)

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the round began (derived from ticks)."""
        return self.tick * self.dt

    def movers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (m, 2), headings (m,) and speeds (m,) of the dynamic obstacles now."""
        t = self.row()
        return self.dyn_pos[t], self.dyn_head[t], self.dyn_speed[t]

    def row(self) -> int:
        """The row of the movers' tracks (``dyn_x``, ``dyn_y``, ``dyn_head``,
        ``dyn_speed``: (ticks, m)) for now: past the limit, their last row. What
        :meth:`hcnm_lab.sensing.sensor.Sensor.read_row` takes."""
        t = int(self.env.now)
        return t if t < self.limit_ticks else self.limit_ticks

    def execute(self, cmd: Command) -> simpy.Event:
        """Start ``cmd``; the returned event succeeds with its :class:`Outcome`."""
        if self._event is not None:
            raise RuntimeError("a behaviour is already running")
        self.begin(cmd)
        if self.engine == "ticks":
            self._event = self.env.event()
            return self._event
        now = int(self.env.now)
        out, end = self.play(now)
        self._event = ev = self.env.timeout(end - now, out)
        # its first callback: a run(until=ev) that stops on it runs the callbacks before
        # its own and leaves the rest for later (simpy's step)
        ev.callbacks.append(self._ended)
        return ev

    def begin(self, cmd: Command) -> None:
        """Start ``cmd`` as the next decision's behaviour (:meth:`execute`'s first half)."""
        s = self.state
        self.robot.begin(s, cmd)
        self._cmd_start = (s.x, s.y)
        self._cmd_ticks = 0
        self.decision += 1
        self._read_at = None

    def play(self, now: int) -> tuple[Outcome, int]:
        """Play the behaviour :meth:`begin` started at tick ``now`` to its end, without
        the clock (the event engine's half of :meth:`execute`): its outcome and the tick
        where it ends."""
        if now < self.limit_ticks and (self._kernel_ok if self.robot is self._kernel_robot
                                       else self.play_compiles()):
            return self._play_compiled(now)
        return self._play(now)

    def _ended(self, _ev: simpy.Event) -> None:
        self._event = None

    def read_after(self, play, args: tuple) -> None:
        """Play behaviours with ``play`` instead of :func:`kernels.run_disk`: a compiled
        function that takes run_disk's arguments, then ``args``, returns what run_disk
        returns, and after a behaviour that ended in it (not on ``DEFER``) reads a
        sensor where the robot stopped (as :func:`hcnm_lab.sensing.kernels.play_and_read`
        does). :meth:`was_read` then says the reading is of now. The engine knows no
        more of it: one call a decision instead of two."""
        self._play_fn, self._after, self._tail = play, tuple(args), None

    @property
    def reader(self):
        """The compiled call that plays a behaviour: :func:`kernels.run_disk`, or the
        reader :meth:`read_after` gave."""
        return self._play_fn

    def was_read(self) -> bool:
        """The reader of :meth:`read_after` read the robot's pose and the movers now: the
        last behaviour ended in its call, at this tick, and nothing has moved the robot
        since (the pose it read is the robot's)."""
        s = self.state
        return self._read_at == (self.decision, int(self.env.now), s.x, s.y, s.heading)

    # -- a tick ----------------------------------------------------------------------
    def _row(self, t: int, flag: bool) -> None:
        """Record the robot's pose at tick ``t`` (``flag``: a collision tick)."""
        if not self.record:
            return
        if self.rows == len(self.traj):
            self.traj = np.concatenate([self.traj, np.zeros_like(self.traj)])
        s = self.state
        self.traj[self.rows] = (t, s.x, s.y, s.heading, self.decision, flag)
        self.rows += 1

    def _tick(self, t: int) -> Outcome | None:
        """Play tick ``t`` of the running behaviour; its :class:`Outcome` if it ends."""
        s, robot = self.state, self.robot
        self._cmd_ticks += 1
        if self._waiting is not None:  # recovering: free once no mover overlaps
            out = self._waiting
            out.ticks = self._cmd_ticks
            self._row(t, True)  # still in contact: flagged like the collision tick
            if t >= self.limit_ticks:
                out.timed_out = self.timed_out = True
            if out.timed_out or not self._touching_mover(t):
                self._waiting = None
                return out
            return None
        last_free = (s.x, s.y)
        done = robot.step(s, t)
        self.path_length += s.moved
        hit = ""
        for bx, by in robot.bodies(s, t):
            if self.field.collides(bx, by):
                hit = "static"
                break
            if self.has_dynamic and self._touches(t, bx, by):
                hit = "dynamic"
                break
        out_of_time = t >= self.limit_ticks
        if hit:
            self.collisions += 1
            self.collisions_dynamic += hit == "dynamic"
            to = _RECOVER_TO[self.recovery]
            robot.recover(s, self._cmd_start if to == 0.0 else last_free if to == 1.0
                          else (s.x, s.y))
            self._row(t, True)
            self.timed_out = out_of_time
            self.ended = self.recovery == "end"
            out = Outcome(self._cmd_ticks, collided=True, timed_out=out_of_time, obstacle=hit,
                          ended=self.ended)
            if self.recovery in _WAITING and not out_of_time \
                    and self.has_dynamic and self._touching_mover(t):
                self._waiting = out
                return None
            return out
        self._row(t, False)
        gx, gy = self.scene.goal
        ex, ey = s.x - gx, s.y - gy
        if ex * ex + ey * ey <= self.scene.goal_tolerance ** 2:
            self.arrived = True
            return Outcome(self._cmd_ticks, arrived=True)
        if out_of_time:
            self.timed_out = True
            return Outcome(self._cmd_ticks, timed_out=True)
        return Outcome(self._cmd_ticks) if done else None

    def _touches(self, t: int, x: float, y: float) -> bool:
        """A body circle centred at (x, y) touches a mover at tick ``t``."""
        dyn, bodies, verts, inflate2 = self.dyn_movers
        return kernels.touching(dyn, t, x, y, bodies, verts, inflate2)

    def _touching_mover(self, t: int) -> bool:
        s = self.state
        return any(self._touches(t, bx, by) for bx, by in self.robot.bodies(s, t))

    # -- the per-tick reference --------------------------------------------------------
    def _physics(self):
        timeout = self.env.timeout
        while True:
            yield timeout(1)
            if self._event is None:  # nothing running: the controller has stopped
                continue
            out = self._tick(int(self.env.now))
            if out is not None:
                ev, self._event = self._event, None
                ev.succeed(out)

    # -- the event engine ----------------------------------------------------------------
    def _play(self, t: int) -> tuple[Outcome, int]:
        """The behaviour from tick ``t`` on, tick by tick: its outcome and last tick."""
        while True:
            t += 1
            out = self._tick(t)
            if out is not None:
                return out, t

    def play_compiles(self) -> bool:
        """The robot moves as the disk does, so :func:`kernels.run_disk` can play it."""
        robot = self.robot
        if robot is not self._kernel_robot:
            self._kernel_robot = robot
            cls = type(robot)
            self._kernel_ok = all(getattr(cls, m) is getattr(DiskRobot, m)
                                  for m in _DISK_MOTION)
            gx, gy = self.scene.goal
            self._consts[:] = (self.limit_ticks, robot.turn_step, robot.adv_step, gx, gy,
                               self.scene.goal_tolerance ** 2, self.inflate ** 2,
                               float(self.recovery in _WAITING), _RECOVER_TO[self.recovery])
        return self._kernel_ok

    def kernel_args(self) -> tuple:
        """What the compiled call takes after run_disk's first five arguments (state,
        tick, rows, decision, trajectory): the scene's and robot's constants, the movers,
        the free region, then :meth:`read_after`'s arguments. For a robot the kernel can
        play (:meth:`play` decides)."""
        if self._tail is None:
            self.play_compiles()
            dyn, bodies, verts, _ = self.dyn_movers
            self._tail = (self._consts, dyn, bodies, verts, *self.field.grid().packed(),
                          *self._after)
        return self._tail

    def pack(self, st: np.ndarray) -> None:
        """Write the running behaviour's state into ``st`` as run_disk reads it (13
        doubles: pose, remaining motion, path length, ticks so far, waiting, collisions,
        dynamic collisions, the behaviour's start)."""
        s, w = self.state, self._waiting
        _STATE.pack_into(st, 0, s.x, s.y, s.heading, s.rem_turn, s.rem_adv, s.rem_wait,
                         self.path_length, self._cmd_ticks, _CODES[w.obstacle] if w else 0,
                         self.collisions, self.collisions_dynamic, *self._cmd_start)

    def unpack(self, st: np.ndarray) -> None:
        """Read the running behaviour's state back from ``st`` (:meth:`pack`'s layout;
        the start is the engine's own, which the kernel only reads)."""
        s = self.state
        (s.x, s.y, s.heading, s.rem_turn, s.rem_adv, rem_wait, self.path_length,
         ticks, wait, collisions, collisions_dynamic, _, _) = _STATE.unpack_from(st)
        s.rem_wait, self._cmd_ticks = int(rem_wait), int(ticks)
        self.collisions, self.collisions_dynamic = int(collisions), int(collisions_dynamic)
        self._waiting = (Outcome(0, collided=True, obstacle=_OBSTACLE[int(wait)])
                         if wait else None)

    def _play_compiled(self, t: int) -> tuple[Outcome, int]:
        """:meth:`_play` in the compiled kernel, with a tick it is unsure of in Python."""
        st = self._st
        tail = self.kernel_args()
        if self.record and len(self.traj) - self.rows < self.limit_ticks - t + 2:
            self.traj = np.concatenate([self.traj, np.zeros_like(self.traj)])
        s = self.state
        while True:
            self.pack(st)
            code, t, self.rows, timed_out = self._play_fn(st, t, self.rows, self.decision,
                                                          self.traj, *tail)
            self.unpack(st)
            if code != kernels.DEFER:
                break
            self.deferred += 1
            t += 1
            out = self._tick(t)  # a tick too close to the boundary: shapely decides
            if out is not None:
                return out, t
        if self._after:
            self._read_at = (self.decision, t, s.x, s.y, s.heading)
        n = self._cmd_ticks
        if code == kernels.DONE:
            return Outcome(n), t
        if code == kernels.ARRIVED:
            self.arrived = True
            return Outcome(n, False, True), t
        self.timed_out = timed_out
        if code == kernels.TIMED_OUT:
            return Outcome(n, False, False, True), t
        self.ended = self.recovery == "end"
        return Outcome(n, True, False, timed_out, _OBSTACLE[code], self.ended), t

    # -- after a round -----------------------------------------------------------------
    def trajectory(self) -> np.ndarray:
        """The recorded trajectory as an (n, 6) array: tick, x, y, heading, decision,
        collision flag (1 on a collision tick and while waiting in contact with a mover)."""
        return self.traj[:self.rows].copy()

    def min_clearance(self) -> float:
        """Least clearance of the body over the recorded trajectory (static and movers),
        excluding the ticks flagged as collisions; NaN without such ticks
        (:meth:`clearances`)."""
        c = self.clearances()
        return float(c.min()) if len(c) else math.nan

    def clearances(self, cap: float = 0.0) -> np.ndarray:
        """The body's clearance (m) to the nearest static obstacle, wall or mover at each
        recorded tick not flagged as a collision, in tick order. Exact wherever it is
        below ``cap`` and at the least tick; elsewhere it may be a lower bound that is
        itself at least ``cap`` (:func:`least_distances`), which is all that counting the
        ticks within ``cap`` (the near-misses, :mod:`hcnm_lab.core.metrics`) or the least
        clearance need. Exact for a disk; for a robot of several circles it measures
        from the centre with :attr:`body_radius`."""
        tr = self.trajectory()
        tr = tr[tr[:, 5] == 0]
        if len(tr) == 0:
            return np.empty(0)
        import shapely

        x, y = tr[:, 1], tr[:, 2]
        r = self.robot.body_radius
        sc = self.scene
        c = np.full(len(tr), math.inf)
        if sc.walls_are_obstacles:
            c = np.minimum(c, np.minimum.reduce([x, y, sc.width - x, sc.height - y]) - r)
        if self.has_dynamic:
            ticks = tr[:, 0].astype(int)
            pts = None
            for j, d in enumerate(sc.dynamic):
                mx, my = self.dyn_x[ticks, j], self.dyn_y[ticks, j]
                if d.body is None:
                    dd = np.hypot(mx - x, my - y) - d.radius
                else:
                    pts = shapely.points(x, y) if pts is None else pts
                    dd = shapely.distance(
                        shapely.polygons(d.outline_at(mx, my, self.dyn_head[ticks, j])), pts)
                c = np.minimum(c, dd - r)
        if sc.obstacles:
            c = np.minimum(c, least_distances(sc.obstacle_union, x, y, r, cap,
                                              float(c.min())))
        return c


#: Every this many trajectory points, :func:`least_distances` measures exactly.
SAMPLE_EVERY = 16


def least_distances(geom, x: np.ndarray, y: np.ndarray, r: float, cap: float = 0.0,
                    known: float = math.inf) -> np.ndarray:
    """``shapely.distance(geom, points(x, y)) - r`` per point, measuring only the points
    that can matter: every :data:`SAMPLE_EVERY`-th point exactly, then each point whose
    bound (distance is 1-Lipschitz: its sample's distance minus how far the point is from
    it) is at most ``cap`` or the least value known (``known``, another obstacle's, or
    the samples'). Every other point gets its bound, which is above both. So every value
    below ``cap`` is exact, and the least value is measured whenever it is below
    ``known``: ``min(known, result.min())`` is the full minimum."""
    import shapely

    hx, hy = x[::SAMPLE_EVERY], y[::SAMPLE_EVERY]  # the samples: the head of each block
    exact = shapely.distance(geom, shapely.points(hx, hy)) - r
    owner = np.arange(len(x)) // SAMPLE_EVERY  # each point's sample
    out = exact[owner] - np.hypot(x - hx[owner], y - hy[owner])  # the bounds
    out[::SAMPLE_EVERY] = exact
    near = np.flatnonzero(out <= max(cap, min(known, float(exact.min()))) + 1e-9)
    near = near[near % SAMPLE_EVERY != 0]  # the samples are measured already
    if len(near):
        out[near] = shapely.distance(geom, shapely.points(x[near], y[near])) - r
    return out
