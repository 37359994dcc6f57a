"""The reference guidance law: wind-aware homing, energy management, a final leg into the wind.

A pure class, no ROS: :class:`HomingGuidance` takes what a stack knows at one control tick
(:class:`Navigation`: position and height relative to the target, ground velocity, compass
heading) and returns the two brake positions (:class:`BrakeCommand`). The node
``homing_guidance`` wraps it, and the offline guided flights call the very same class. Its
tick is written once, as functions of floats and per-flight state vectors
(:func:`wind_tick`, :func:`homing_tick`): the class calls them as Python, a batch of many
flights compiled (:meth:`.controller.HomingController.batch`).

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


def wrap_rad(angle: float) -> float:
    """``angle`` in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


# --- The law's tick on floats ----------------------------------------------------------------
# The estimator and the law are functions of floats and of per-flight state vectors (lists of
# floats in the classes below, rows of arrays in a batch), numba-compatible: the one-flight
# classes call them as Python, HomingController.batch compiled over many flights at once
# (:mod:`.controller`). Each vector's slots are named by the tuple that lays it out.

#: Ridge on the wind, per sample: picks the smallest wind where the data leave it open.
WIND_RIDGE = 1e-3
#: Spread of the window's headings (1 - R^2, R the length of their mean unit vector: 0 on a
#: straight leg, 1 over a full turn) from which wind and airspeed are both observable.
MIN_HEADING_SPREAD = 0.1

#: The state of one wind estimator: the samples in the window and the ring slot of the
#: oldest, the running sums over the window of sin psi, cos psi, v_E, v_N, v_E sin psi + v_N
#: cos psi and v_up (each tick adds its terms and takes off those that leave the window, so a
#: tick costs the same however long the window), and the last estimate observed in a turn
#: (``observed`` 1 once there is one).
WIND_STATE = ('count', 'head', 'sum_sin', 'sum_cos', 'sum_east', 'sum_north', 'sum_along',
              'sum_up', 'observed', 'observed_east', 'observed_north', 'observed_airspeed',
              'observed_sink')  # fmt: skip
(W_COUNT, W_HEAD, W_SIN, W_COS, W_EAST, W_NORTH, W_ALONG, W_UP, W_OBSERVED, W_OBSERVED_EAST,
 W_OBSERVED_NORTH, W_OBSERVED_AIRSPEED, W_OBSERVED_SINK) = range(len(WIND_STATE))  # fmt: skip
#: A sample in the window's ring: its time, then its terms of the sums, in WIND_STATE's order.
RING_COLUMNS = 7
#: Samples a new ring holds; it doubles when full (:func:`regrow_ring`), so it needs no
#: control rate: a 30 s window at 10 Hz (301 samples) grows it to 512.
RING_START_SAMPLES = 64

#: What the law is doing, by the code in its state (the index in this tuple).
MODES = tuple(GuidanceMode)
MODE_WAITING, MODE_HOMING, MODE_LOITER, MODE_FINAL = (
    MODES.index(GuidanceMode.WAITING),
    MODES.index(GuidanceMode.HOMING),
    MODES.index(GuidanceMode.LOITER),
    MODES.index(GuidanceMode.FINAL),
)
#: The state of one law: its mode's code, whether it said the target is out of reach, a
#: notice to be said (with the distance and reach it names), and the last wind estimate
#: (``has_wind`` 1 once there is one).
LAW_STATE = ('mode', 'said_out_of_reach', 'notice', 'notice_distance_m', 'notice_reach_m',
             'has_wind', 'wind_east_mps', 'wind_north_mps', 'airspeed_mps',
             'sink_mps')  # fmt: skip
(L_MODE, L_SAID, L_NOTICE, L_NOTICE_DISTANCE, L_NOTICE_REACH, L_HAS_WIND, L_WIND_EAST,
 L_WIND_NORTH, L_AIRSPEED, L_SINK) = range(len(LAW_STATE))  # fmt: skip
#: The gains as the law's tick reads them: a vector in GAIN_SPECS' order (:func:`gains_vector`).
GAIN_NAMES = tuple(spec.name for spec in GAIN_SPECS)
G_HEADING_GAIN = GAIN_NAMES.index('heading_gain_per_rad')
G_FINAL_LEG = GAIN_NAMES.index('final_leg_time_s')
G_LOITER_RADIUS = GAIN_NAMES.index('loiter_radius_m')
G_LOITER_EXCESS = GAIN_NAMES.index('loiter_excess_m')
G_LOITER_BRAKE = GAIN_NAMES.index('loiter_brake')
G_COMMIT_MARGIN = GAIN_NAMES.index('commit_margin_m')
G_TURN_RADIUS = GAIN_NAMES.index('turn_radius_m')
G_WIND_WINDOW = GAIN_NAMES.index('wind_window_s')
G_MIN_SINK = GAIN_NAMES.index('min_sink_mps')

#: The functions a batch compiles (numba), callees first.
COMPILED = ('wrap_rad', 'steer', 'wind_tick', 'homing_tick', 'regrow_ring')


def gains_vector(gains: HomingGains) -> tuple[float, ...]:
    """The gains as :func:`homing_tick` reads them (:data:`GAIN_NAMES`)."""
    return tuple(float(getattr(gains, name)) for name in GAIN_NAMES)


def wind_tick(state, ring, window_s, time_s, heading_rad, velocity_east_mps,
              velocity_north_mps, velocity_up_mps):  # fmt: skip
    """One tick of the wind estimate: ``(wind east, wind north, airspeed, sink)``, m/s.

    ``state`` is :data:`WIND_STATE`, ``ring`` the window's samples, :data:`RING_COLUMNS`
    floats each, with room for one more (:func:`regrow_ring`). The least squares of the
    window (the module's docstring, item 1), held from the last turn on a straight leg.
    """
    sin_psi, cos_psi = math.sin(heading_rad), math.cos(heading_rad)
    ve, vn, vu = velocity_east_mps, velocity_north_mps, velocity_up_mps
    along = ve * sin_psi + vn * cos_psi
    capacity = len(ring) // RING_COLUMNS
    count, head = int(state[W_COUNT]), int(state[W_HEAD])
    slot = (head + count) % capacity * RING_COLUMNS
    ring[slot] = time_s
    ring[slot + 1], ring[slot + 2], ring[slot + 3] = sin_psi, cos_psi, ve
    ring[slot + 4], ring[slot + 5], ring[slot + 6] = vn, along, vu
    state[W_SIN] += sin_psi
    state[W_COS] += cos_psi
    state[W_EAST] += ve
    state[W_NORTH] += vn
    state[W_ALONG] += along
    state[W_UP] += vu
    count += 1
    while ring[head * RING_COLUMNS] < time_s - window_s:
        old = head * RING_COLUMNS
        state[W_SIN] -= ring[old + 1]
        state[W_COS] -= ring[old + 2]
        state[W_EAST] -= ring[old + 3]
        state[W_NORTH] -= ring[old + 4]
        state[W_ALONG] -= ring[old + 5]
        state[W_UP] -= ring[old + 6]
        head = (head + 1) % capacity
        count -= 1
    state[W_COUNT], state[W_HEAD] = count, head
    n = count
    ridge = WIND_RIDGE * n
    sum_s, sum_c, sum_e, sum_n = state[W_SIN], state[W_COS], state[W_EAST], state[W_NORTH]
    sum_v, sum_up = state[W_ALONG], state[W_UP]
    sink = -sum_up / n
    spread = 1.0 - (sum_s * sum_s + sum_c * sum_c) / (n * n)
    observed = state[W_OBSERVED] != 0.0
    if spread < MIN_HEADING_SPREAD and observed:
        return state[W_OBSERVED_EAST], state[W_OBSERVED_NORTH], state[W_OBSERVED_AIRSPEED], sink
    # Normal equations [[n+r, 0, S], [0, n+r, C], [S, C, n]] (wE, wN, V) = (E, N, P),
    # solved by eliminating the wind: V (n - (S^2 + C^2) / (n + r)) = P - (S E + C N) / (n + r)
    a = n + ridge
    denominator = n - (sum_s * sum_s + sum_c * sum_c) / a
    airspeed = (sum_v - (sum_s * sum_e + sum_c * sum_n) / a) / denominator
    wind_e = (sum_e - sum_s * airspeed) / a
    wind_n = (sum_n - sum_c * airspeed) / a
    if airspeed <= sink:  # a glide ratio under 1 is no ram-air canopy: not believed
        if observed:
            return (state[W_OBSERVED_EAST], state[W_OBSERVED_NORTH],
                    state[W_OBSERVED_AIRSPEED], state[W_OBSERVED_SINK])  # fmt: skip
        return 0.0, 0.0, math.hypot(sum_e, sum_n) / n, sink
    if spread >= MIN_HEADING_SPREAD:
        state[W_OBSERVED] = 1.0
        state[W_OBSERVED_EAST], state[W_OBSERVED_NORTH] = wind_e, wind_n
        state[W_OBSERVED_AIRSPEED], state[W_OBSERVED_SINK] = airspeed, sink
    return wind_e, wind_n, airspeed, sink


def regrow_ring(old, new, state) -> None:
    """Copy the window's samples from ring ``old`` to the larger ``new``, oldest first."""
    capacity = len(old) // RING_COLUMNS
    head = int(state[W_HEAD])
    for k in range(int(state[W_COUNT])):
        source = (head + k) % capacity * RING_COLUMNS
        for column in range(RING_COLUMNS):
            new[k * RING_COLUMNS + column] = old[source + column]
    state[W_HEAD] = 0


def steer(heading_gain_per_rad, command_rad, heading_rad):
    """Left and right brakes that turn ``heading_rad`` onto ``command_rad`` (proportional)."""
    error = wrap_rad(command_rad - heading_rad)
    asymmetric = min(max(heading_gain_per_rad * error, -1.0), 1.0)
    return max(-asymmetric, 0.0), max(asymmetric, 0.0)


def homing_tick(law, wind, ring, gains, time_s, east_m, north_m, height_m, velocity_east_mps,
                velocity_north_mps, velocity_up_mps, heading_rad, gliding):  # fmt: skip
    """The law at one tick (the module's docstring): ``(left, right)`` brakes.

    ``law`` is :data:`LAW_STATE`, ``wind`` and ``ring`` the estimator's (:func:`wind_tick`),
    ``gains`` :func:`gains_vector`'s; the rest :class:`Navigation`'s fields.
    """
    if not gliding:
        law[L_MODE] = MODE_WAITING
        return 0.0, 0.0
    wind_e, wind_n, airspeed, sink = wind_tick(
        wind, ring, gains[G_WIND_WINDOW], time_s, heading_rad, velocity_east_mps,
        velocity_north_mps, velocity_up_mps,
    )  # fmt: skip
    law[L_HAS_WIND] = 1.0
    law[L_WIND_EAST], law[L_WIND_NORTH], law[L_AIRSPEED], law[L_SINK] = (
        wind_e, wind_n, airspeed, sink
    )  # fmt: skip
    t_go = max(height_m, 0.0) / max(sink, gains[G_MIN_SINK])
    speed = math.hypot(wind_e, wind_n)
    if speed >= CALM_WIND_MPS:
        downwind_e, downwind_n = wind_e / speed, wind_n / speed
        final_s = gains[G_FINAL_LEG]
    else:
        downwind_e, downwind_n, final_s = 0.0, 0.0, 0.0
    start = (airspeed - speed) * final_s  # signed distance of P_f downwind
    time_to_final = t_go - final_s
    if time_to_final <= 0.0 and final_s > 0.0:
        # the air track that ends on the target now: from the final approach point, it
        # points into the wind
        law[L_MODE] = MODE_FINAL
        aim_e = -wind_e * t_go - east_m
        aim_n = -wind_n * t_go - north_m
        return steer(gains[G_HEADING_GAIN], math.atan2(aim_e, aim_n), heading_rad)
    time_to_final = max(time_to_final, 0.0)
    aim_e = start * downwind_e - wind_e * time_to_final - east_m
    aim_n = start * downwind_n - wind_n * time_to_final - north_m
    distance = math.hypot(aim_e, aim_n)
    reach = airspeed * time_to_final
    if distance - reach > OUT_OF_REACH_MARGIN_M and law[L_SAID] == 0.0:
        law[L_SAID] = law[L_NOTICE] = 1.0
        law[L_NOTICE_DISTANCE], law[L_NOTICE_REACH] = distance, reach
    bearing = math.atan2(aim_e, aim_n)
    # the way there: the turn onto the bearing (an arc of the turn radius), then straight
    way = distance + gains[G_TURN_RADIUS] * abs(wrap_rad(bearing - heading_rad))
    excess = reach - way
    if law[L_MODE] == MODE_LOITER:
        loiter = excess > gains[G_COMMIT_MARGIN]  # until the height left is what the way needs
    else:
        loiter = distance < gains[G_LOITER_RADIUS] and excess > gains[G_LOITER_EXCESS]
    if loiter:
        law[L_MODE] = MODE_LOITER
        return 0.0, gains[G_LOITER_BRAKE]
    law[L_MODE] = MODE_HOMING
    return steer(gains[G_HEADING_GAIN], bearing, heading_rad)


def out_of_reach_notice(distance_m: float, reach_m: float) -> str:
    """What the law says, once, when the target is out of reach."""
    return (
        f'target out of reach: {distance_m:.0f} m to fly through the air, '
        f'{reach_m:.0f} m of air track left for it; flying straight at it'
    )


# --- The one-flight classes ------------------------------------------------------------------


class WindEstimator:
    """Least squares of ``v_ground = w + V (sin psi, cos psi)`` over a sliding window.

    :func:`wind_tick` on this estimator's :attr:`state` and :attr:`ring`.
    """

    RIDGE = WIND_RIDGE
    MIN_HEADING_SPREAD = MIN_HEADING_SPREAD

    def __init__(self, window_s: float):
        self.window_s = window_s
        #: :data:`WIND_STATE`, and the window's samples (:func:`wind_tick`).
        self.state = [0.0] * len(WIND_STATE)
        self.ring = [0.0] * (RING_START_SAMPLES * RING_COLUMNS)

    def make_room(self) -> None:
        """Double the ring before a tick that would overflow it (:func:`regrow_ring`)."""
        if self.state[W_COUNT] * RING_COLUMNS >= len(self.ring):
            ring = [0.0] * (2 * len(self.ring))
            regrow_ring(self.ring, ring, self.state)
            self.ring = ring

    def update(self, nav: Navigation) -> WindEstimate:
        """Add one tick and return the estimate over the window."""
        self.make_room()
        return WindEstimate(
            *wind_tick(self.state, self.ring, self.window_s, nav.time_s, nav.heading_rad,
                       nav.velocity_east_mps, nav.velocity_north_mps, nav.velocity_up_mps)
        )  # fmt: skip


class HomingGuidance:
    """The reference law: :class:`Navigation` in, :class:`BrakeCommand` out (see module doc).

    :func:`homing_tick` on this law's :attr:`state` and its :attr:`estimator`'s.
    """

    def __init__(self, gains: Optional[HomingGains] = None):
        self.gains = gains or HomingGains()
        self.gains_vector = gains_vector(self.gains)
        self.estimator = WindEstimator(self.gains.wind_window_s)
        #: :data:`LAW_STATE`.
        self.state = [0.0] * len(LAW_STATE)
        self._notices: list = []

    @property
    def mode(self) -> GuidanceMode:
        """What the law did at the last tick."""
        return MODES[int(self.state[L_MODE])]

    @property
    def wind(self) -> Optional[WindEstimate]:
        """The last tick's wind estimate (None before the first gliding tick)."""
        s = self.state
        if not s[L_HAS_WIND]:
            return None
        return WindEstimate(s[L_WIND_EAST], s[L_WIND_NORTH], s[L_AIRSPEED], s[L_SINK])

    def take_notices(self) -> list:
        """Messages for the operator since the last call (each said once), e.g. out of reach."""
        notices, self._notices = self._notices, []
        return notices

    def collect_notices(self) -> None:
        """Keep the notice :func:`homing_tick` raised at the last tick, if it did."""
        s = self.state
        if s[L_NOTICE]:
            s[L_NOTICE] = 0.0
            self._notices.append(out_of_reach_notice(s[L_NOTICE_DISTANCE], s[L_NOTICE_REACH]))

    def update(self, nav: Navigation) -> BrakeCommand:
        """The brakes for this tick."""
        estimator = self.estimator
        estimator.make_room()
        left, right = homing_tick(
            self.state, estimator.state, estimator.ring, self.gains_vector, nav.time_s,
            nav.east_m, nav.north_m, nav.height_m, nav.velocity_east_mps,
            nav.velocity_north_mps, nav.velocity_up_mps, nav.heading_rad, nav.gliding,
        )  # fmt: skip
        self.collect_notices()
        return BrakeCommand(left, right)
