"""The reference guidance law: wind-aware homing, energy management, a final leg into the wind.

A pure class, no ROS: :class:`HomingGuidance` takes what a stack knows at one control tick
(:class:`Navigation`: position and height relative to the target, ground velocity, compass
heading) and returns the two brake positions (:class:`BrakeCommand`). The node
``homing_guidance`` wraps it, and the offline guided flights call the very same class.

The law, in the air mass (docs/guidance.md gives the reasoning):

1. **Wind and airspeed** are estimated from the ground velocity and the heading over a
   sliding window: ``v_ground = w + V (sin psi, cos psi)`` is linear in the wind ``w`` and
   the horizontal airspeed ``V``, so a 3 x 3 least-squares solve gives both, once the
   headings in the window differ enough (a turn). On a straight leg the wind along the track
   cannot be told from the airspeed: the estimate of the last window with a turn in it is
   held; before any turn, a small ridge on ``w`` takes the smallest wind that explains the
   data (the crosswind).
2. **Time to go** ``t_go = height / sink`` (the sink rate averaged over the same window).
3. **Final leg**: the last ``final_leg_time_s`` are flown into the wind. Flown from
   ``P_f = (V - |w|) T_f w_hat`` (downwind of the target when the canopy penetrates the
   wind, upwind of it when the wind is the stronger), a straight leg into the wind ends on
   the target. On the leg the law homes through the air on the target itself,
   ``target - w t_go``, which from ``P_f`` is straight into the wind and corrects an arrival
   off the point. In a calm there is no final leg.
4. **Homing**: until then, fly towards where ``P_f`` is in the air mass now,
   ``P_f - w (t_go - T_f)``: a point that drifts with the wind, so that flying straight at it
   through the air arrives over ``P_f`` when the final leg is due.
5. **Energy management**: close to that point with more height than it needs (the air
   track it can still fly, ``V (t_go - T_f)``, exceeds the way there by ``loiter_excess_m``),
   it turns at a constant bank over it until the air track left is the way there (plus
   ``commit_margin_m``), then commits to it. The way is the distance plus the turn onto its
   bearing, an arc of ``turn_radius_m`` (without the turn, a canopy that commits while
   heading away arrives late by the turn). A constant bank circles a point fixed in the
   air mass, which is where the aim point is, so the spiral drifts with it.
6. **Out of reach**: when the distance through the air exceeds what it can fly (by more than
   ``OUT_OF_REACH_MARGIN_M``, so that the last seconds of a homing do not count), it flies
   straight at the aim point (the best it can do) and says so once.

The heading is held by a proportional law on the heading error, ``delta_a = k e`` clipped to
[-1, 1], pulled on the right brake for a right turn.
"""

from collections import deque
from dataclasses import dataclass, fields
import enum
import math
from typing import Optional

from ..model.parameters import InputSpec

#: Below this estimated wind (m/s) the air is taken as calm: no final leg.
CALM_WIND_MPS = 0.5
#: A target is out of reach when the air track to it exceeds what the height can fly by more
#: than this, m (so that the last seconds of a homing, where both tend to 0, do not count).
OUT_OF_REACH_MARGIN_M = 50.0


class GuidanceMode(enum.Enum):
    """What the law is doing at a tick."""

    WAITING = 'waiting'  # not gliding yet: brakes off
    HOMING = 'homing'
    LOITER = 'loiter'
    FINAL = 'final'


@dataclass(frozen=True)
class Navigation:
    """What a stack knows at one control tick, from its sensors.

    Positions are metres east and north of the target and the height above it; the ground
    velocity is east-north-up in m/s; the heading is the compass heading of the canopy
    (the direction of the air velocity), radians clockwise from true north.
    """

    time_s: float
    east_m: float
    north_m: float
    height_m: float
    velocity_east_mps: float
    velocity_north_mps: float
    velocity_up_mps: float
    heading_rad: float
    gliding: bool


@dataclass(frozen=True)
class BrakeCommand:
    """Brake positions in [0, 1]: 0 off, 1 fully pulled."""

    left: float
    right: float


#: The law's settings: name, default, bound, unit, meaning (the node's parameters too). The
#: defaults suit a cargo canopy of 5 to 15 m/s airspeed; docs/guidance.md gives the reasons.
GAIN_SPECS: tuple[InputSpec, ...] = (
    InputSpec('heading_gain_per_rad', 1.0, 0.0, 20.0, '1/rad',
              'asymmetric brake per radian of heading error', lower_open=True),
    InputSpec('final_leg_time_s', 20.0, 0.0, 120.0, 's', 'time flown into the wind at the end'),
    InputSpec('loiter_radius_m', 150.0, 0.0, 5000.0, 'm',
              'the spiral starts within this of the aim point', lower_open=True),
    InputSpec('loiter_excess_m', 150.0, 0.0, 5000.0, 'm',
              'air track to spare for a spiral to start'),
    InputSpec('loiter_brake', 0.6, 0.0, 1.0, '1', 'asymmetric brake in the spiral',
              lower_open=True),
    InputSpec('commit_margin_m', 10.0, 0.0, 5000.0, 'm',
              'air track to spare when the spiral is left'),
    InputSpec('turn_radius_m', 25.0, 0.0, 5000.0, 'm', 'turn radius at full brake'),
    InputSpec('wind_window_s', 30.0, 1.0, 600.0, 's', 'window of the wind estimate'),
    InputSpec('min_sink_mps', 0.5, 0.0, 20.0, 'm/s', 'floor of the sink rate in the time to go',
              lower_open=True),
)  # fmt: skip
GAIN_SPECS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in GAIN_SPECS}


@dataclass(frozen=True)
class HomingGains:
    """The law's settings (:data:`GAIN_SPECS`), each checked against its bound."""

    heading_gain_per_rad: float = GAIN_SPECS_BY_NAME['heading_gain_per_rad'].default
    final_leg_time_s: float = GAIN_SPECS_BY_NAME['final_leg_time_s'].default
    loiter_radius_m: float = GAIN_SPECS_BY_NAME['loiter_radius_m'].default
    loiter_excess_m: float = GAIN_SPECS_BY_NAME['loiter_excess_m'].default
    loiter_brake: float = GAIN_SPECS_BY_NAME['loiter_brake'].default
    commit_margin_m: float = GAIN_SPECS_BY_NAME['commit_margin_m'].default
    turn_radius_m: float = GAIN_SPECS_BY_NAME['turn_radius_m'].default
    wind_window_s: float = GAIN_SPECS_BY_NAME['wind_window_s'].default
    min_sink_mps: float = GAIN_SPECS_BY_NAME['min_sink_mps'].default

    def __post_init__(self) -> None:
        for field in fields(self):
            spec = GAIN_SPECS_BY_NAME[field.name]
            object.__setattr__(self, field.name, spec.check(getattr(self, field.name)))


@dataclass(frozen=True)
class WindEstimate:
    """Wind (towards east, north), horizontal airspeed and sink rate, m/s."""

    east_mps: float
    north_mps: float
    airspeed_mps: float
    sink_mps: float

    @property
    def speed_mps(self) -> float:
        """Wind speed, m/s."""
        return math.hypot(self.east_mps, self.north_mps)


class WindEstimator:
    """Least squares of ``v_ground = w + V (sin psi, cos psi)`` over a sliding window."""

    #: Ridge on the wind, per sample: picks the smallest wind where the data leave it open.
    RIDGE = 1e-3
    #: Spread of the window's headings (1 - R^2, R the length of their mean unit vector: 0 on
    #: a straight leg, 1 over a full turn) from which wind and airspeed are both observable.
    MIN_HEADING_SPREAD = 0.1

    def __init__(self, window_s: float):
        self._window_s = window_s
        self._samples: deque = deque()
        #: Running sums over the window of sin psi, cos psi, v_E, v_N, v_E sin psi + v_N cos
        #: psi and v_up: each tick adds its terms and takes off those that leave the window,
        #: so a tick costs the same however long the window (a new sum per tick was 60 % of a
        #: guided flight's time at a 30 s window).
        self._sums = [0.0] * 6
        self._observed: Optional[WindEstimate] = None

    def update(self, nav: Navigation) -> WindEstimate:
        """Add one tick and return the estimate over the window."""
        sin_psi, cos_psi = math.sin(nav.heading_rad), math.cos(nav.heading_rad)
        ve, vn = nav.velocity_east_mps, nav.velocity_north_mps
        terms = (sin_psi, cos_psi, ve, vn, ve * sin_psi + vn * cos_psi, nav.velocity_up_mps)
        self._samples.append((nav.time_s, terms))
        sums = self._sums
        for k, term in enumerate(terms):
            sums[k] += term
        while self._samples[0][0] < nav.time_s - self._window_s:
            _, old = self._samples.popleft()
            for k, term in enumerate(old):
                sums[k] -= term
        n = len(self._samples)
        ridge = self.RIDGE * n
        sum_s, sum_c, sum_e, sum_n, sum_v, sum_up = sums
        sink = -sum_up / n
        spread = 1.0 - (sum_s * sum_s + sum_c * sum_c) / (n * n)
        if spread < self.MIN_HEADING_SPREAD and self._observed is not None:
            held = self._observed
            return WindEstimate(held.east_mps, held.north_mps, held.airspeed_mps, sink)
        # Normal equations [[n+r, 0, S], [0, n+r, C], [S, C, n]] (wE, wN, V) = (E, N, P),
        # solved by eliminating the wind: V (n - (S^2 + C^2) / (n + r)) = P - (S E + C N) / (n + r)
        a = n + ridge
        denominator = n - (sum_s * sum_s + sum_c * sum_c) / a
        airspeed = (sum_v - (sum_s * sum_e + sum_c * sum_n) / a) / denominator
        wind_e = (sum_e - sum_s * airspeed) / a
        wind_n = (sum_n - sum_c * airspeed) / a
        estimate = WindEstimate(wind_e, wind_n, airspeed, sink)
        if airspeed <= sink:  # a glide ratio under 1 is no ram-air canopy: not believed
            return self._observed or WindEstimate(0.0, 0.0, math.hypot(sum_e, sum_n) / n, sink)
        if spread >= self.MIN_HEADING_SPREAD:
            self._observed = estimate
        return estimate


def wrap_rad(angle: float) -> float:
    """``angle`` in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


class HomingGuidance:
    """The reference law: :class:`Navigation` in, :class:`BrakeCommand` out (see module doc)."""

    def __init__(self, gains: Optional[HomingGains] = None):
        self.gains = gains or HomingGains()
        self._wind = WindEstimator(self.gains.wind_window_s)
        self.mode = GuidanceMode.WAITING
        self.wind: Optional[WindEstimate] = None
        self._said_out_of_reach = False
        self._notices: list = []

    def take_notices(self) -> list:
        """Messages for the operator since the last call (each said once), e.g. out of reach."""
        notices, self._notices = self._notices, []
        return notices

    def update(self, nav: Navigation) -> BrakeCommand:
        """The brakes for this tick."""
        if not nav.gliding:
            self.mode = GuidanceMode.WAITING
            return BrakeCommand(0.0, 0.0)
        g = self.gains
        wind = self.wind = self._wind.update(nav)
        t_go = max(nav.height_m, 0.0) / max(wind.sink_mps, g.min_sink_mps)
        speed = wind.speed_mps
        if speed >= CALM_WIND_MPS:
            downwind = (wind.east_mps / speed, wind.north_mps / speed)
            final_s = g.final_leg_time_s
        else:
            downwind, final_s = (0.0, 0.0), 0.0
        start = (wind.airspeed_mps - speed) * final_s  # signed distance of P_f downwind
        time_to_final = t_go - final_s
        if time_to_final <= 0.0 and final_s > 0.0:
            # the air track that ends on the target now: from the final approach point, it
            # points into the wind
            self.mode = GuidanceMode.FINAL
            aim_e = -wind.east_mps * t_go - nav.east_m
            aim_n = -wind.north_mps * t_go - nav.north_m
            return self._steer(math.atan2(aim_e, aim_n), nav.heading_rad)
        time_to_final = max(time_to_final, 0.0)
        aim_e = start * downwind[0] - wind.east_mps * time_to_final - nav.east_m
        aim_n = start * downwind[1] - wind.north_mps * time_to_final - nav.north_m
        distance = math.hypot(aim_e, aim_n)
        reach = wind.airspeed_mps * time_to_final
        if distance - reach > OUT_OF_REACH_MARGIN_M and not self._said_out_of_reach:
            self._said_out_of_reach = True
            self._notices.append(
                f'target out of reach: {distance:.0f} m to fly through the air, '
                f'{reach:.0f} m of air track left for it; flying straight at it'
            )
        bearing = math.atan2(aim_e, aim_n)
        # the way there: the turn onto the bearing (an arc of the turn radius), then straight
        way = distance + g.turn_radius_m * abs(wrap_rad(bearing - nav.heading_rad))
        excess = reach - way
        if self.mode is GuidanceMode.LOITER:
            loiter = excess > g.commit_margin_m  # until the height left is what the way needs
        else:
            loiter = distance < g.loiter_radius_m and excess > g.loiter_excess_m
        if loiter:
            self.mode = GuidanceMode.LOITER
            return BrakeCommand(0.0, g.loiter_brake)
        self.mode = GuidanceMode.HOMING
        return self._steer(bearing, nav.heading_rad)

    def _steer(self, command_rad: float, heading_rad: float) -> BrakeCommand:
        error = wrap_rad(command_rad - heading_rad)
        asymmetric = min(max(self.gains.heading_gain_per_rad * error, -1.0), 1.0)
        return BrakeCommand(max(-asymmetric, 0.0), max(asymmetric, 0.0))
