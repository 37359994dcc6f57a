"""One drop of the real-time node, without ROS: snapshot, clock, stepping and phases.

The node is a thin shell around :class:`DropSession`: at deploy it builds
:class:`DropSettings` from its parameter values (the snapshot), asks :func:`predict` for the
deploy reply, and then on every timer tick calls :meth:`DropSession.tick` with the wall clock
and publishes what comes back. Nothing here imports rclpy, so all of it is tested without a
ROS graph.

Time
    The simulated time of a tick is ``(wall time since deploy) * real_time_factor``, from a
    monotonic clock, so late ticks never accumulate drift; the drop ends at
    ``t_f2 + glide_duration_s`` (a reefed drop's t_f2 as flown, known at disreef) or at
    touchdown, whichever comes first, and the last tick
    publishes the state at exactly that end. The stamp of a tick is
    ``epoch + simulated time``, where ``epoch`` is the wall clock (ns since the Unix epoch) at
    deploy, moved later if needed so that stamps never run backwards from one drop to the next.
    So the first message of a drop, published at deploy, is the state at t = 0 and carries
    ``epoch``; every later stamp minus that one is the simulated time of the message.

Ground track
    The ``path`` topic's poses: one every :data:`PATH_SPACING_S` of simulated time, and the
    last state of the drop (the landing point when it lands); a tick is ``path_due`` at most
    every :data:`PATH_PERIOD_S` of wall time (2 Hz), and at the end of the drop.

Phases
    ``idle`` (node started, or a drop reached the end of its glide), ``initial_inflation``
    (from deploy), ``filling`` (from t_f1), ``gliding`` (from t_f2), ``landed`` (touchdown) and
    ``aborted`` (abort service, or a tick that failed); with a reefed stage ``reefed`` (from
    t_f1) and ``disreef`` (from t_r1) come between the initial inflation and filling (from
    t_d). ``idle``, ``landed`` and ``aborted``
    end a drop; the node then accepts the next deploy. A tick that crosses several phase
    boundaries at once reports each of them, in order.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from parafoil_sim.flight_loop import Flight
from parafoil_sim.model.guided import GuidedSample
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.solver_outputs import reefed_outputs, snatch_outputs
from parafoil_sim.model.stepper import drop_end_s, opening_step_s, Phase, PHASE_OF_STAGE
from parafoil_sim.node.drop_settings import (
    ABORTED,
    DropSettings,
    FINAL_PHASES,
    IDLE,
    LANDED,
)
from parafoil_sim.sensors.landing import LandingSummary
from parafoil_sim.sensors.telemetry import SensorReadings, TelemetrySample

#: Simulated time between two poses of the ground track (``path``), s.
PATH_SPACING_S = 0.5
#: Shortest wall time between two ``path`` messages, s (at most 2 Hz; the end of a drop also
#: sends one).
PATH_PERIOD_S = 0.5


@dataclass(frozen=True)
class Prediction:
    """The offline model's figures for a drop, quoted in the deploy reply."""

    peak_force_n: float
    peak_time_s: float
    t_f1_s: float
    #: None for a reefed drop that lands before disreef (its t_f2 is timed from there).
    t_f2_s: Optional[float]
    landed: bool
    final_time_s: float
    #: The snatch at line stretch (docs/model.md): the model's peak tension and its time, the
    #: largest line force F_k + T; None without a snatch.
    snatch_force_n: Optional[float] = None
    snatch_time_s: Optional[float] = None
    peak_line_force_n: Optional[float] = None
    #: The reefed stage (docs/model.md): the largest opening force of the initial inflation
    #: and the reefed stage and its time, and of the disreef inflation and the filling (None
    #: without a reefed stage; the disreef's too for a drop landed before disreef).
    reefed_peak_force_n: Optional[float] = None
    reefed_peak_time_s: Optional[float] = None
    disreef_peak_force_n: Optional[float] = None
    disreef_peak_time_s: Optional[float] = None

    def reply(self) -> str:
        """Return the deploy reply of the contract, e.g. ``deployed: peak opening force ...``.

        With a reefed stage it goes on ``; reefed peak 3677.1 N at 1.093 s; disreef peak
        3798.3 N at 4.755 s`` (``t_f2 not reached`` and no disreef peak for a drop that
        lands before disreef); then, with a snatch, ``; snatch 21729.5 N at 3.94 ms; peak
        line force 23715.7 N``.
        """
        t_f2 = 'not reached' if self.t_f2_s is None else f'{self.t_f2_s:.3f} s'
        text = (
            f'deployed: peak opening force {self.peak_force_n:.1f} N at {self.peak_time_s:.3f} s;'
            f' t_f1 {self.t_f1_s:.3f} s; t_f2 {t_f2}'
        )
        if self.reefed_peak_force_n is not None:
            text += (
                f'; reefed peak {self.reefed_peak_force_n:.1f} N'
                f' at {self.reefed_peak_time_s:.3f} s'
            )
        if self.disreef_peak_force_n is not None:
            text += (
                f'; disreef peak {self.disreef_peak_force_n:.1f} N'
                f' at {self.disreef_peak_time_s:.3f} s'
            )
        if self.snatch_force_n is not None:
            text += (
                f'; snatch {self.snatch_force_n:.1f} N at {1000.0 * self.snatch_time_s:.2f} ms;'
                f' peak line force {self.peak_line_force_n:.1f} N'
            )
        return text


#: Glide window of the deploy prediction, s: the reply quotes the peak opening force, which
#: comes in the opening or, for a climbing deploy, within seconds of full open; an hour of
#: glide (glide_duration_s's bound) would take the prediction past its budget on a loaded
#: machine (140 to 320 ms at load 3, from 20 km with a glide ratio of 30), ten minutes 65 ms.
PREDICTION_GLIDE_S = 600.0


def predict(settings: DropSettings) -> Prediction:
    """Solve the drop offline (``simulate_drop``, some 30 ms) for the deploy reply.

    Over the opening and at most :data:`PREDICTION_GLIDE_S` of its glide.
    """
    glide_s = min(settings.glide_duration_s, PREDICTION_GLIDE_S)
    result = simulate_drop(settings.inputs, glide_duration_s=glide_s)
    summary = result.summary
    line_force, snatch_force, snatch_time, _ = snatch_outputs(result)
    return Prediction(
        peak_force_n=float(summary.peak_force_n),
        peak_time_s=float(summary.peak_time_s),
        t_f1_s=float(summary.t_f1_s),
        t_f2_s=None if summary.t_f2_s is None else float(summary.t_f2_s),
        landed=bool(summary.landed),
        final_time_s=float(summary.final_time_s),
        snatch_force_n=snatch_force,
        snatch_time_s=snatch_time,
        peak_line_force_n=None if snatch_force is None else line_force,
        **reefed_outputs(result),
    )


#: A tick is late when it comes more than this many periods after the previous one.
LATE_TICK_PERIODS = 1.5
#: Window of the achieved tick rate, s.
RATE_WINDOW_S = 1.0


@dataclass(frozen=True)
class TrackPoint:
    """One pose of the ground track: simulated time, stamp, ``map`` position, orientation."""

    time_s: float
    stamp_ns: int
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]


class GroundTrack:
    """The poses of the ``path`` topic, sampled from the ticks, and when to send it."""

    def __init__(self) -> None:
        self.points: list[TrackPoint] = []
        self._last_sent_wall_s: Optional[float] = None

    def keeps(self, time_s: float, last: bool) -> bool:
        """True if a point at ``time_s`` is kept: first, last, or PATH_SPACING_S on."""
        points = self.points
        return not points or last or time_s - points[-1].time_s >= PATH_SPACING_S

    def offer(self, point: TrackPoint, last: bool) -> None:
        """Keep ``point`` if :meth:`keeps` says so."""
        if self.keeps(point.time_s, last):
            self.points.append(point)

    def due(self, wall_now_s: float, last: bool) -> bool:
        """True when ``path`` is sent at this tick: PATH_PERIOD_S after the last one, or last."""
        sent = self._last_sent_wall_s
        if not (last or sent is None or wall_now_s - sent >= PATH_PERIOD_S):
            return False
        self._last_sent_wall_s = wall_now_s
        return True


class Tick(NamedTuple):
    """What one tick publishes: the state, its stamp, new phases, and whether the drop ended.

    ``telemetry`` is the instruments' truth at the state; ``sensors`` what the sensors report
    (the truth plus this tick's noise when sensor_noise is on). A named tuple: one is built
    per tick.
    """

    sample: GuidedSample
    stamp_ns: int
    phases: tuple[Phase, ...]
    finished: bool
    telemetry: TelemetrySample
    sensors: SensorReadings
    #: True when this tick sends the ground track (``path``).
    path_due: bool = False

    @property
    def time_s(self) -> float:
        """Simulated time of the state, s."""
        return self.sample.time_s


class DropSession:
    """One running drop: steps the model to wall time times the real-time factor.

    Parameters
    ----------
    settings
        The snapshot taken at deploy.
    wall_start_s
        Monotonic wall clock at deploy, s (``time.monotonic()``).
    epoch_ns
        Stamp of simulated time zero, ns since the Unix epoch.
    """

    def __init__(self, settings: DropSettings, wall_start_s: float, epoch_ns: int) -> None:
        self.settings = settings
        self.wall_start_s = wall_start_s
        self.epoch_ns = int(epoch_ns)
        self._phases = settings.opening_phases
        self._t_r1_s = settings.inputs.constants.t_r1_s  # disreef (t_f1 without a reefed stage)
        self._flight = Flight(
            settings.inputs,
            settings.telemetry,
            settings.guided,
            opening_step_s=opening_step_s(settings.inputs),
            descent_model=settings.descent_model,
        )
        # read once (derived from the inputs, 8 us), and again at a reefed drop's disreef
        self._end_time_s = drop_end_s(self._flight.plant, settings.glide_duration_s)
        self._recent_wall_s: deque[float] = deque()
        self.late_ticks = 0
        self._last_time_s: Optional[float] = None
        self.phase = IDLE
        self._stage = None  # the model's stage at the last tick
        self.finished = False
        self.ticks = 0
        self.largest_force_n = 0.0
        #: Where and how the drop touched down (None until it lands).
        self.landing: Optional[LandingSummary] = None
        #: The ground track sent on ``path``.
        self.track = GroundTrack()
        #: The instruments' truth at the last tick (None before the first).
        self.telemetry: Optional[TelemetrySample] = None

    @property
    def end_time_s(self) -> float:
        """Simulated time at which the drop ends unless it lands first, s.

        ``t_f2 + glide_duration_s`` with t_f2 as flown: a reefed drop's is infinite until the
        tick that reaches disreef t_r1.
        """
        return self._end_time_s

    @property
    def time_s(self) -> float:
        """Simulated time of the last tick, s (0 before the first)."""
        return self._last_time_s or 0.0

    def sim_time_s(self, wall_now_s: float) -> float:
        """Simulated time that belongs to the wall clock ``wall_now_s``, s, within the drop."""
        elapsed = max(0.0, wall_now_s - self.wall_start_s)
        return min(elapsed * self.settings.real_time_factor, self._end_time_s)

    def set_brake_command(self, left: float, right: float) -> None:
        """Hold the brake command ``(left, right)`` (each in [0, 1]) from the next tick on.

        Before full opening it is held and acts from t_f2 (the model's rule); the brakes in
        effect are in each tick's sample (``left_brake``, ``right_brake``).
        """
        self._flight.plant.set_command(left, right)

    def stamp_ns(self, time_s: float) -> int:
        """Stamp of the simulated time ``time_s``, ns since the Unix epoch."""
        return self.epoch_ns + round(time_s * 1e9)

    def tick(self, wall_now_s: float) -> Tick:
        """Advance to the simulated time of ``wall_now_s`` and return what to publish.

        Raises
        ------
        FloatingPointError
            If the state is not finite (:meth:`parafoil_sim.flight_loop.Flight.step`); the
            caller then calls :meth:`abort`, as for anything else the stepper raises.
        """
        if self.finished:
            raise RuntimeError('the drop has ended; start a new session')
        t_s = self.sim_time_s(wall_now_s)
        if self._end_time_s == math.inf and t_s > self._t_r1_s:  # reefed, past disreef
            # its t_f2, and so the drop's end, is set at disreef: fly there first (a step
            # boundary anyway), then hold the tick within the end
            self._flight.plant.advance_to(self._t_r1_s)
            self._end_time_s = drop_end_s(self._flight.plant, self.settings.glide_duration_s)
            t_s = min(t_s, self._end_time_s)
        step = self._flight.step(t_s, self.ticks)
        sample, telemetry = step.sample, step.truth
        time_s = float(sample.time_s)
        if sample.stage == self._stage and not sample.landed and time_s < self._end_time_s:
            phases = ()  # the stage of the last tick, whose phase is the current one
        else:
            phases = self._new_phases(time_s, sample)
            self._stage = sample.stage
        self._count_tick(wall_now_s)
        self._last_time_s = time_s
        self.telemetry = telemetry
        self.ticks += 1
        self.largest_force_n = max(self.largest_force_n, sample.opening_force_n)
        if phases:
            self.phase = phases[-1]
        if sample.landed and self.landing is None:
            self.landing = self._flight.landing(sample)
        self.finished = self.phase in FINAL_PHASES
        stamp_ns = self.stamp_ns(time_s)
        if self.track.keeps(time_s, self.finished):  # a pose of the ground track
            x, y, z = telemetry.odometry_position_m  # the centre of mass, as the odometry
            position = (float(x), float(y), float(z))
            point = TrackPoint(time_s, stamp_ns, position, tuple(telemetry.orientation_xyzw))
            self.track.offer(point, self.finished)
        path_due = self.track.due(wall_now_s, self.finished)
        return Tick(
            sample, stamp_ns, phases, self.finished, telemetry, step.readings, path_due=path_due
        )

    def achieved_rate_hz(self, wall_now_s: float) -> float:
        """Ticks per second over the last second of wall time (since deploy if shorter), Hz.

        The tick at deploy opens the window and is not counted.
        """
        start = max(wall_now_s - RATE_WINDOW_S, self.wall_start_s)
        span = wall_now_s - start
        if span <= 0.0:
            return 0.0
        return sum(1 for w in self._recent_wall_s if start < w <= wall_now_s) / span

    def _count_tick(self, wall_now_s: float) -> None:
        recent = self._recent_wall_s
        if recent and wall_now_s - recent[-1] > LATE_TICK_PERIODS * self.settings.period_s:
            self.late_ticks += 1
        recent.append(wall_now_s)
        while recent[0] <= wall_now_s - RATE_WINDOW_S:
            recent.popleft()

    def abort(self) -> str:
        """End the drop; return the phase to publish (``aborted``)."""
        self.finished = True
        self.phase = ABORTED
        return ABORTED

    def _new_phases(self, time_s: float, sample: GuidedSample) -> tuple[Phase, ...]:
        # The stage of the model at this time (t_f1 and t_f2 belong to filling; with a
        # reefed stage t_f1 to reefed, t_r1 to disreef), and every stage passed since the
        # last tick, in order.
        order = self._phases
        reached = order.index(PHASE_OF_STAGE[sample.stage])
        passed = -1 if self._last_time_s is None else order.index(self.phase)
        phases = list(order[passed + 1 : reached + 1])
        if sample.landed:
            phases.append(LANDED)
        elif time_s >= self._end_time_s:
            phases.append(IDLE)
        return tuple(phases)
