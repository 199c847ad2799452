"""Robot bodies and their motion, one tick at a time (docs/model.md §1).

A behaviour reaches the engine as a :class:`Command` (turn, advance, wait). The default
robot, ``disk``, turns in place at its turn rate and then advances at its speed; a robot
plugin (e.g. the robotic fish) subclasses :class:`DiskRobot` and overrides
:meth:`DiskRobot.step` and :meth:`DiskRobot.bodies`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hcnm_lab.core.registry import ROBOTS
from hcnm_lab.core.schema import RobotCfg

#: Remaining turn (rad) or distance (m) below this counts as done: float steps such as
#: five 0.02 m advances leave ~1e-17 of 0.1 m, which must not cost an extra tick.
EPS = 1e-9


@dataclass(frozen=True, slots=True)
class Command:
    """One leaf behaviour as motion: turn in place, then advance, or wait.

    Attributes:
        turn: Radians, positive counter-clockwise.
        advance: Metres, >= 0.
        wait_ticks: Ticks to stand still (used when turn and advance are 0).
    """

    turn: float = 0.0
    advance: float = 0.0
    wait_ticks: int = 0


class RobotState:
    """The mutable pose and the remaining motion of the running command."""

    __slots__ = ("x", "y", "heading", "rem_turn", "rem_adv", "rem_wait", "moved")

    def __init__(self, x: float, y: float, heading: float):
        self.x, self.y, self.heading = x, y, heading
        self.rem_turn = 0.0
        self.rem_adv = 0.0
        self.rem_wait = 0
        self.moved = 0.0


@ROBOTS.register("disk", params=RobotCfg)
class DiskRobot:
    """The paper's robot: a disk (0.5 m diameter) that turns in place, then advances.

    Args:
        cfg: Body and motion parameters.
        dt: Seconds per tick.
        rng: The robot's own generator (unused by the disk; noisy robots draw from it).
    """

    def __init__(self, cfg: RobotCfg, dt: float, rng=None):
        self.cfg = cfg
        self.radius = float(cfg.radius)
        self.d_s = float(cfg.d_s)
        self.speed = float(cfg.speed)
        self.dt = float(dt)
        self.turn_step = math.radians(cfg.turn_rate_deg_s) * dt
        self.adv_step = cfg.speed * dt

    @property
    def body_radius(self) -> float:
        """Radius of each collision circle returned by :meth:`bodies`."""
        return self.radius

    def begin(self, s: RobotState, cmd: Command) -> None:
        """Start executing ``cmd`` from state ``s``."""
        s.rem_turn = cmd.turn
        s.rem_adv = cmd.advance
        s.rem_wait = cmd.wait_ticks

    def step(self, s: RobotState, tick: int) -> bool:
        """Advance one tick; True when the command has finished with this tick."""
        s.moved = 0.0
        if s.rem_turn > EPS or s.rem_turn < -EPS:
            d = self.turn_step if s.rem_turn > 0 else -self.turn_step
            if abs(d) >= abs(s.rem_turn):
                d = s.rem_turn
            s.heading += d
            s.rem_turn -= d
            if abs(s.rem_turn) <= EPS:
                s.rem_turn = 0.0
        elif s.rem_adv > EPS:
            d = self.adv_step if self.adv_step < s.rem_adv else s.rem_adv
            s.x += d * math.cos(s.heading)
            s.y += d * math.sin(s.heading)
            s.rem_adv -= d
            s.moved = d
        elif s.rem_wait > 0:
            s.rem_wait -= 1
        return not (s.rem_turn > EPS or s.rem_turn < -EPS or s.rem_adv > EPS or s.rem_wait > 0)

    def recover(self, s: RobotState, start: tuple[float, float]) -> None:
        """After a collision: back to where the behaviour started, keeping the heading it
        had turned to (docs/model.md §1; restoring the heading too traps it at a wall)."""
        s.x, s.y = start
        s.rem_turn = s.rem_adv = 0.0
        s.rem_wait = 0

    def bodies(self, s: RobotState, tick: int) -> tuple[tuple[float, float], ...]:
        """Centres of the collision circles (radius :attr:`body_radius`)."""
        return ((s.x, s.y),)

    def command_ticks(self, cmd: Command) -> int:
        """Ticks ``cmd`` takes when nothing interrupts it."""
        n_turn = math.ceil(abs(cmd.turn) / self.turn_step - EPS) if cmd.turn else 0
        n_adv = math.ceil(cmd.advance / self.adv_step - EPS) if cmd.advance else 0
        return n_turn + n_adv + (cmd.wait_ticks if not (n_turn or n_adv) else 0)
