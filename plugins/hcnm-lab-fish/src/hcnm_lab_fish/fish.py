"""The robotic fish of Sec. 4.3: a body wave (Eq. 27) that drives it and sways its head.

Eq. 27 gives the lateral displacement of the body midline at distance ``x`` behind the
snout at time ``t``::

    f_B(x, t) = (c1 x + c2 x^2) sin(omega t + k x),  k = 2 pi / lambda_w,  omega = 2 pi f

with ``x`` measured from the snout towards the tail. As written, the phase is constant
along ``x = x0 - lambda_w f t``: the shape travels headwards. The paper's sign is kept;
nothing below depends on it (reversing k mirrors the whole motion in time).

The paper gives only Eq. 27; how the wave moves the fish is ours, kept small:

* Recoil. A free-swimming body cannot push its whole midline sideways or spin it: with
  uniform mass, zero net lateral and angular momentum means the midline actually seen is
  Eq. 27 minus its least-squares line over the body,
  ``y(x, t) = f_B(x, t) - a(t) - b(t) (x - L/2)``. What remains at the head is a lateral
  sway (about +/- 13 mm at the snout with the defaults) and a yaw (about +/- 11.5 deg).
* Heading. The fish senses with and swims along its head's direction,
  ``psi + delta(t)`` with ``delta(t) = -atan(dy/dx)`` at the head circle: the sway
  perturbs the heading. ``psi``, the mean heading, is what behaviours turn.
* Thrust. Lighthill's reactive thrust grows with the square of the tail tip's lateral
  velocity, ``d f_B / dt (L, t) ~ cos(omega t + k L)``; the forward speed follows it,
  ``u(t) = 2 speed cos^2(omega t + k L)``, whose mean over a beat is ``speed``.
* Body. Circles of radius ``radius`` (half the body width), at most ``radius`` apart,
  from the head circle (its front at the snout) to the tail circle (its back at the tail
  tip), on the mean body axis; where the wave swings the midline by more than half a
  radius about the body's centre, a pair of circles at +/- that swing widens it. Every
  circle counts for collisions. The robot's position ``(x, y)`` is the body's centre
  (the centroid a camera tracks): sensing, arrival and the trajectory use it.
* Turns happen in place about the body's centre at ``turn_rate_deg_s`` (a C-start turn):
  head and tail swing ``L/2 - radius`` around it. The wave keeps beating during turns and
  waits.

The collision body is the region the body sweeps over a beat rather than its shape at
one instant, so it does not change while the fish holds still: the pose the engine puts
it back to after a collision is free again (for a collision while turning, see
:meth:`FishRobot.begin`). The fish draws no random numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from annotated_types import Gt, IsFinite
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.core.schema import RobotCfg
from hcnm_lab.engine.robots import EPS, Command, DiskRobot, RobotState

#: Points of the midpoint rule for the recoil line over the body.
RECOIL_POINTS = 256


@dataclass
class FishCfg(RobotCfg):
    """The robotic fish's body and wave (Eq. 27); the values are written once, in
    conf/robot/fish.yaml (a small, 0.3 m fish; a key missing there is an error).

    Attributes:
        radius: Half the body width (m); every body circle has this radius.
        speed: Mean forward speed over a tail beat (m/s).
        turn_rate_deg_s: Rate of the in-place turn about the body's centre.
        d_s: Minimum dangerous distance (m), for every body circle.
        c1: Linear coefficient of the wave's amplitude envelope (dimensionless).
        c2: Quadratic coefficient of the envelope (1/m).
        wavelength: lambda_w, the body wave's wavelength (m); k = 2 pi / wavelength.
        f: Tail-beat frequency (Hz); omega = 2 pi f.
        body_length: Snout to tail tip (m).
    """

    name: str
    radius: Annotated[float, Gt(0)]
    speed: Annotated[float, Gt(0)]
    v_max: float
    turn_rate_deg_s: float
    d_s: float
    c1: IsFinite[float]
    c2: IsFinite[float]
    wavelength: Annotated[float, Gt(0)]
    f: Annotated[float, Gt(0)]
    body_length: Annotated[float, Gt(0)]

    def check(self) -> None:
        """The body holds its head circle (one line, keyed ``robot.*``); each value's own
        bounds are declared on its field."""
        if self.body_length < 2 * self.radius:
            raise ConfigError("robot.body_length", f"must be at least 2 * robot.radius = "
                              f"{2 * self.radius:g} m; got {self.body_length:g}")

    def check_clock(self, dt: float) -> None:
        """A tick samples each tail beat at least four times."""
        if self.f * dt > 0.25:
            raise ConfigError("robot.f", f"at most 1 / (4 sim.dt) = {0.25 / dt:g} Hz, so that a "
                              f"tick samples each tail beat at least 4 times; got {self.f:g}")


def body_wave(x: float, t: float, c1: float, c2: float, k: float, omega: float) -> float:
    """Eq. 27: lateral displacement (m) of the midline ``x`` m behind the snout at ``t`` s."""
    return (c1 * x + c2 * x * x) * math.sin(omega * t + k * x)


def body_wave_slope(x: float, t: float, c1: float, c2: float, k: float, omega: float) -> float:
    """d f_B / dx of Eq. 27 at (x, t)."""
    ph = omega * t + k * x
    return (c1 + 2.0 * c2 * x) * math.sin(ph) + (c1 * x + c2 * x * x) * k * math.cos(ph)


class FishRobot(DiskRobot):
    """The robotic fish (Sec. 4.3, Eq. 27); see the module docstring for the model.

    Args:
        cfg: A :class:`FishCfg`.
        dt: Seconds per tick.
        rng: Unused: the fish is deterministic.

    ``cfg`` is taken as checked (:meth:`FishCfg.check`, :meth:`FishCfg.check_clock`).
    """

    def __init__(self, cfg: FishCfg, dt: float, rng=None):
        super().__init__(cfg, dt, rng)
        self.c1, self.c2 = float(cfg.c1), float(cfg.c2)
        self.k = 2.0 * math.pi / float(cfg.wavelength)
        self.omega = 2.0 * math.pi * float(cfg.f)
        self.length = float(cfg.body_length)
        r, L = self.radius, self.length
        n = max(1, math.ceil((L - 2.0 * r) / r - EPS) + 1)
        #: Axial positions (m behind the snout) of the body circles' centres, head first.
        self.xs = tuple(r + i * (L - 2.0 * r) / (n - 1) for i in range(n)) if n > 1 else (L / 2,)
        #: The head circle's and the body centre's axial positions.
        self.x_head, self.x_centre = self.xs[0], L / 2.0
        self._recoil_coefficients()
        #: (ahead of the centre, to the left) of every collision circle, in metres.
        self.offsets = self._body_offsets()
        self._state: RobotState | None = None
        self._sway = 0.0  # the head yaw delta currently included in the state's heading
        self._psi_before = 0.0  # mean heading before the last tick
        self._turning = False  # the last tick was a turning tick

    # -- the wave ----------------------------------------------------------------------
    def _recoil_coefficients(self) -> None:
        # f_B = A(x) (sin(wt) cos(kx) + cos(wt) sin(kx)), so the recoil line a + b (x - L/2)
        # is linear in sin(wt), cos(wt): a(t) = a_s sin + a_c cos, b(t) likewise.
        L, k, m = self.length, self.k, RECOIL_POINTS
        xs = [(i + 0.5) * L / m for i in range(m)]
        amp = [self.c1 * x + self.c2 * x * x for x in xs]
        xc = L / 2.0
        sxx = sum((x - xc) ** 2 for x in xs)
        pairs = list(zip(amp, xs, strict=True))
        self.a_s = sum(a * math.cos(k * x) for a, x in pairs) / m
        self.a_c = sum(a * math.sin(k * x) for a, x in pairs) / m
        self.b_s = sum(a * math.cos(k * x) * (x - xc) for a, x in pairs) / sxx
        self.b_c = sum(a * math.sin(k * x) * (x - xc) for a, x in pairs) / sxx

    def recoil(self, t: float) -> tuple[float, float]:
        """(a(t), b(t)): offset and slope of the least-squares line of Eq. 27 over the body."""
        s, c = math.sin(self.omega * t), math.cos(self.omega * t)
        return self.a_s * s + self.a_c * c, self.b_s * s + self.b_c * c

    def midline(self, x: float, t: float) -> float:
        """y(x, t): Eq. 27 minus the recoil line, the midline's lateral offset (m)."""
        a, b = self.recoil(t)
        fb = body_wave(x, t, self.c1, self.c2, self.k, self.omega)
        return fb - a - b * (x - self.length / 2.0)

    def head_yaw(self, t: float) -> float:
        """delta(t), radians: the head's direction relative to the mean heading."""
        _, b = self.recoil(t)
        slope = body_wave_slope(self.x_head, t, self.c1, self.c2, self.k, self.omega) - b
        return -math.atan(slope)

    def forward_speed(self, t: float) -> float:
        """u(t) = 2 speed cos^2(omega t + k L): thrust follows the tail's lateral speed."""
        c = math.cos(self.omega * t + self.k * self.length)
        return 2.0 * self.speed * c * c

    def wag(self, x: float) -> float:
        """Amplitude (m) over a beat of the midline at ``x`` about the body's centre,
        ``max_t |y(x, t) - y(L/2, t)|`` (exact: the difference is a sinusoid in t)."""
        quarter = math.pi / (2.0 * self.omega)  # omega t = pi/2 reads the sine part
        ds = self.midline(x, quarter) - self.midline(self.x_centre, quarter)
        dc = self.midline(x, 0.0) - self.midline(self.x_centre, 0.0)
        return math.hypot(ds, dc)

    def _body_offsets(self) -> tuple[tuple[float, float], ...]:
        out = []
        for x in self.xs:
            ahead, amp = self.x_centre - x, self.wag(x)
            out.append((ahead, 0.0))
            if amp > self.radius / 2.0:
                out += [(ahead, amp), (ahead, -amp)]
        return tuple(out)

    # -- the robot interface -------------------------------------------------------------
    def mean_heading(self, s: RobotState) -> float:
        """psi: the state's heading without the head's yaw."""
        return s.heading - (self._sway if s is self._state else 0.0)

    def begin(self, s: RobotState, cmd: Command) -> None:
        """Start ``cmd``; a new state object (a new round) starts unswayed."""
        if s is not self._state:
            self._state, self._sway = s, 0.0
        self._turning = False
        super().begin(s, cmd)

    def recover(self, s: RobotState, start: tuple[float, float]) -> None:
        """After a collision: the centre back where the behaviour began (the engine's
        rule) and, when the collision came while turning (head or tail swept into an
        obstacle), that tick's turn taken back too, so the body is out of the obstacle;
        keeping the colliding heading suits a disk, not a long body."""
        if self._turning:
            s.heading = self._psi_before + self._sway
        super().recover(s, start)

    def step(self, s: RobotState, tick: int) -> bool:
        """One tick: turn psi in place, or swim u(t) dt along psi + delta(t), or wait."""
        t = tick * self.dt
        psi = self._psi_before = self.mean_heading(s)
        delta = self.head_yaw(t)
        s.moved = 0.0
        self._turning = s.rem_turn > EPS or s.rem_turn < -EPS
        if self._turning:
            d = self.turn_step if s.rem_turn > 0 else -self.turn_step
            if abs(d) >= abs(s.rem_turn):
                d = s.rem_turn
            psi += d
            s.rem_turn -= d
            if abs(s.rem_turn) <= EPS:
                s.rem_turn = 0.0
        elif s.rem_adv > EPS:
            d = min(self.forward_speed(t) * self.dt, s.rem_adv)
            s.x += d * math.cos(psi + delta)
            s.y += d * math.sin(psi + delta)
            s.rem_adv -= d
            s.moved = d
        elif s.rem_wait > 0:
            s.rem_wait -= 1
        s.heading = psi + delta
        self._state, self._sway = s, delta
        return not (s.rem_turn > EPS or s.rem_turn < -EPS or s.rem_adv > EPS or s.rem_wait > 0)

    def bodies(self, s: RobotState, tick: int) -> tuple[tuple[float, float], ...]:
        """Centres of the collision circles (module docstring), head first."""
        psi = self.mean_heading(s)
        ux, uy = math.cos(psi), math.sin(psi)
        return tuple((s.x + ahead * ux - lat * uy, s.y + ahead * uy + lat * ux)
                     for ahead, lat in self.offsets)

    def command_ticks(self, cmd: Command) -> int:
        """Ticks ``cmd`` takes when started at tick 1 (the surge makes it phase dependent)."""
        saved = self._state, self._sway, self._psi_before, self._turning
        s = RobotState(0.0, 0.0, 0.0)
        self.begin(s, cmd)
        tick = 1
        while not self.step(s, tick):
            tick += 1
        self._state, self._sway, self._psi_before, self._turning = saved
        return tick

