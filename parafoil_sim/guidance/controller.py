"""What a controller in the loop is: sensor readings in, brakes out.

Anything with ``update(readings) -> BrakeCommand`` can fly the canopy, offline
(:func:`parafoil_sim.guidance.flight.fly_guided`) and through ROS (``homing_guidance``); a
user's own class is named ``module:Class`` and built with the stack's
:class:`~.navigation.NavigationSettings`. :class:`HomingController` is the reference: the
navigation filter and the homing law, one tick at a time, and many flights at once
(:meth:`HomingController.batch`: the same tick, :func:`controller_tick`, compiled).
"""

import importlib
import sys
import time
from typing import Optional, Protocol, Sequence

import numpy as np

from ..model import atmosphere, geodesy
from ..model.input_specs import InputSpec
from . import compiled, homing, navigation
from .batch import NavigationBatch
from .homing import (
    BrakeCommand,
    gains_vector,
    GuidanceMode,
    homing_tick,
    HomingGains,
    HomingGuidance,
    L_AIRSPEED,
    L_HAS_WIND,
    L_NOTICE,
    L_NOTICE_DISTANCE,
    L_NOTICE_REACH,
    L_WIND_EAST,
    L_WIND_NORTH,
    LAW_STATE,
    MODES,
    out_of_reach_notice,
    regrow_ring,
    RING_COLUMNS,
    RING_START_SAMPLES,
    W_COUNT,
    WIND_STATE,
    WindEstimate,
)
from .navigation import (
    AIR_STATE,
    GLIDING,
    NAVIGATION_CONFIG,
    navigation_config,
    navigation_tick,
    NavigationFilter,
    NavigationInputs,
    NavigationSettings,
    set_air,
)

#: The rate a controller runs at, offline (landing_dispersion's ``control_rate_hz``) and in
#: the ``homing_guidance`` node: one bound for both.
CONTROL_RATE_SPEC = InputSpec(
    'control_rate_hz', 10.0, 0.0, 1000.0, 'Hz', 'rate of the controller', lower_open=True
)


class Controller(Protocol):
    """A guidance and control law in the loop."""

    def update(self, readings: NavigationInputs) -> BrakeCommand:
        """The brakes for this control tick."""


def controller_tick(air, config, law, wind, ring, gains, time_s, latitude_deg, longitude_deg,
                    altitude_m, velocity_east_mps, velocity_north_mps, velocity_up_mps, field_t,
                    static_pressure_pa, gliding):  # fmt: skip
    """One tick of the reference controller: navigate, steer; ``(left, right)`` brakes.

    The law's air estimate feeds the next tick's compass. The states are the filter's
    (``air``, ``config``: :func:`.navigation.navigation_tick`) and the law's (``law``,
    ``wind``, ``ring``, ``gains``: :func:`.homing.homing_tick`); the rest a
    :class:`~.navigation.NavigationInputs`' fields, ``gliding`` its phase is gliding.
    """
    east, north, height, heading = navigation_tick(
        air, config, latitude_deg, longitude_deg, altitude_m, velocity_east_mps,
        velocity_north_mps, velocity_up_mps, field_t, static_pressure_pa,
    )  # fmt: skip
    left, right = homing_tick(
        law, wind, ring, gains, time_s, east, north, height, velocity_east_mps,
        velocity_north_mps, velocity_up_mps, heading, gliding,
    )  # fmt: skip
    if law[L_HAS_WIND] != 0.0:
        set_air(air, law[L_AIRSPEED], law[L_WIND_EAST], law[L_WIND_NORTH])
    return left, right


def batch_tick(flights, time_s, latitude_deg, longitude_deg, altitude_m, velocity_east_mps,
               velocity_north_mps, velocity_up_mps, field_t, static_pressure_pa, gliding, air,
               config, law, wind, ring, gains, left, right):  # fmt: skip
    """:func:`controller_tick` for each row of a tick's readings, into ``left`` and ``right``.

    Row ``r`` is flight ``flights[r]`` at its own time ``time_s[r]`` (the tick's, or at a
    flight's last tick its touchdown: ``NavigationBatch.state_time_s``), whose states are
    row ``flights[r]`` of ``air``,
    ``config``, ``law``, ``wind`` and ``ring``. Returns the most samples a window holds after
    the tick and how many notices were raised.
    """
    longest = 0.0
    notices = 0.0
    for row in range(len(flights)):
        f = flights[row]
        left[row], right[row] = controller_tick(
            air[f], config[f], law[f], wind[f], ring[f], gains, time_s[row], latitude_deg[row],
            longitude_deg[row], altitude_m[row], velocity_east_mps[row],
            velocity_north_mps[row], velocity_up_mps[row],
            (field_t[row, 0], field_t[row, 1], field_t[row, 2]), static_pressure_pa[row],
            gliding[row],
        )  # fmt: skip
        longest = max(longest, wind[f, W_COUNT])
        notices += law[f, L_NOTICE]
    return longest, notices


def regrow_rings(old, new, wind) -> None:
    """:func:`~.homing.regrow_ring` for every flight (row) of a batch."""
    for f in range(len(old)):
        regrow_ring(old[f], new[f], wind[f])


#: The functions the batch compiles: module, names (callees first). The model's two are the
#: barometric height and the target's plane.
COMPILED_SOURCES = (
    (atmosphere, ('pressure_altitude_m',)),
    (geodesy, ('plane_en_m',)),
    (homing, homing.COMPILED),
    (navigation, navigation.COMPILED),
    (sys.modules[__name__], ('controller_tick', 'batch_tick', 'regrow_rings')),
)


class HomingController:
    """The reference controller: :class:`NavigationFilter` then :class:`HomingGuidance`.

    Its tick is :func:`controller_tick` on the filter's and the law's states, as Python;
    :meth:`batch` runs the same function compiled for many flights.
    """

    def __init__(self, settings: NavigationSettings, gains: Optional[HomingGains] = None):
        self.navigation = NavigationFilter(settings)
        self.law = HomingGuidance(gains)

    def update(self, readings: NavigationInputs) -> BrakeCommand:
        """Navigate, then steer; the law's air estimate feeds the next tick's compass."""
        r, law = readings, self.law
        estimator = law.estimator
        estimator.make_room()
        left, right = controller_tick(
            self.navigation.air, self.navigation.config, law.state, estimator.state,
            estimator.ring, law.gains_vector, r.time_s, r.latitude_deg, r.longitude_deg,
            r.altitude_m, r.velocity_east_mps, r.velocity_north_mps, r.velocity_up_mps,
            r.magnetic_field_t, r.static_pressure_pa, r.phase == GLIDING,
        )  # fmt: skip
        law.collect_notices()
        return BrakeCommand(left, right)

    def take_notices(self) -> list:
        """The law's messages since the last call (each said once)."""
        return self.law.take_notices()

    @classmethod
    def batch(
        cls, settings: Sequence[NavigationSettings], gains: Optional[HomingGains] = None
    ) -> 'HomingBatch':
        """Flights ``0 .. len(settings) - 1`` at once, flight k as ``cls(settings[k], gains)``."""
        return HomingBatch(settings, gains)


class HomingBatch:
    """Many :class:`HomingController` flights at once (:class:`.batch.BatchController`).

    Each flight's states are a row of arrays (:data:`~.navigation.AIR_STATE`,
    :data:`~.homing.LAW_STATE`, :data:`~.homing.WIND_STATE`, its window's ring), and a tick
    is :func:`batch_tick`, :func:`controller_tick` compiled (numba), over the flights still
    flying. Flight k's commands are those of ``HomingController(settings[k], gains)`` on the
    same readings. The rings start at :data:`~.homing.RING_START_SAMPLES` samples and double
    before a tick that could overflow one (the batch needs no control rate); a 30 s window at
    10 Hz holds 301 samples, 512 slots of 56 bytes a flight.
    """

    def __init__(
        self, settings: Sequence[NavigationSettings], gains: Optional[HomingGains] = None
    ):
        gains = gains or HomingGains()
        n = len(settings)
        self.gains = np.array(gains_vector(gains))
        self.config = np.array([navigation_config(s) for s in settings], dtype=float).reshape(
            n, len(NAVIGATION_CONFIG)
        )
        self.air = np.zeros((n, len(AIR_STATE)))
        self.law = np.zeros((n, len(LAW_STATE)))
        self.wind = np.zeros((n, len(WIND_STATE)))
        self.ring = np.zeros((n, RING_START_SAMPLES * RING_COLUMNS))
        self._engine = compiled.build(COMPILED_SOURCES)
        self._longest = 0.0  # the most samples a window holds
        self._notices: list[tuple[int, str]] = []

    def __len__(self) -> int:
        return len(self.law)

    def update_batch(self, readings: NavigationBatch) -> tuple[np.ndarray, np.ndarray]:
        """Left and right brakes of ``readings.flights``, in that order."""
        if self._longest * RING_COLUMNS >= self.ring.shape[1]:
            ring = np.zeros((len(self.ring), 2 * self.ring.shape[1]))
            self._engine.regrow_rings(self.ring, ring, self.wind)
            self.ring = ring
        r = readings
        n = len(r.flights)
        left, right = np.empty(n), np.empty(n)
        # each flight's own time, as its one-flight controller reads it (NavigationBatch.inputs)
        times_s = np.full(n, float(r.time_s)) if r.state_time_s is None else r.state_time_s
        self._longest, notices = self._engine.batch_tick(
            np.ascontiguousarray(r.flights, dtype=np.int64), _column(times_s),
            _column(r.latitude_deg),
            _column(r.longitude_deg), _column(r.altitude_m), _column(r.velocity_east_mps),
            _column(r.velocity_north_mps), _column(r.velocity_up_mps),
            _column(r.magnetic_field_t).reshape(n, 3),
            _column(r.static_pressure_pa), np.asarray(r.phase) == GLIDING, self.air,
            self.config, self.law, self.wind, self.ring, self.gains, left, right,
        )  # fmt: skip
        if notices:
            self._collect_notices()
        return left, right

    def _collect_notices(self) -> None:
        for flight in np.flatnonzero(self.law[:, L_NOTICE]):
            state = self.law[flight]
            state[L_NOTICE] = 0.0
            self._notices.append(
                (int(flight), out_of_reach_notice(state[L_NOTICE_DISTANCE], state[L_NOTICE_REACH]))
            )

    def take_notices(self) -> list[tuple[int, str]]:
        """``(flight, message)`` of the law's messages since the last call, in the order said.

        Each flight's message is the one its :class:`HomingController` would say, once (the
        target out of reach); flights that say theirs at the same tick come in flight order.
        """
        notices, self._notices = self._notices, []
        return notices

    def mode(self, flight: int) -> GuidanceMode:
        """What flight ``flight``'s law did at its last tick."""
        return MODES[int(self.law[flight, homing.L_MODE])]

    def wind_estimate(self, flight: int) -> Optional[WindEstimate]:
        """Flight ``flight``'s last wind estimate (None before its first gliding tick)."""
        s = self.law[flight]
        if not s[L_HAS_WIND]:
            return None
        return WindEstimate(
            float(s[L_WIND_EAST]), float(s[L_WIND_NORTH]), float(s[L_AIRSPEED]),
            float(s[homing.L_SINK]),
        )  # fmt: skip


def _column(values) -> np.ndarray:
    """Floats, contiguous: the one layout the compiled tick is compiled (and cached) for."""
    return np.ascontiguousarray(values, dtype=float)


def warm_up_homing_batch() -> float:
    """Compile (or load from the cache) :class:`HomingBatch`'s code; the seconds it took.

    One tick of one flight, and a ring grown: what ``make venv`` runs once per install, so
    that a study's first batch only loads the machine code.
    """
    start = time.perf_counter()
    batch = HomingController.batch([NavigationSettings(0.0, 0.0)])
    one = np.ones(1)
    for tick in range(RING_START_SAMPLES + 1):  # one more than a ring starts with: it grows
        batch.update_batch(
            NavigationBatch(0.1 * tick, np.zeros(1, dtype=np.int64), 0.0 * one, 0.0 * one,
                            0.0 * one, 8.0 * one, one, -3.0 * one, np.full((1, 3), 3e-5),
                            1e5 * one, np.array([GLIDING]))
        )  # fmt: skip
    return time.perf_counter() - start


def load_controller_class(spec: str) -> type:
    """The class named ``module:Class``; ValueError naming what is missing."""
    module_name, _, class_name = spec.partition(':')
    if not module_name or not class_name:
        raise ValueError(f'controller {spec!r}: give it as module:Class')
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f'controller {spec!r}: cannot import {module_name}: {error}') from None
    except Exception as error:  # a user's module: a syntax error, or anything it raises
        raise ValueError(
            f'controller {spec!r}: importing {module_name} raised {one_line(error)}'
        ) from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type) or not callable(getattr(cls, 'update', None)):
        raise ValueError(f'controller {spec!r}: no class {class_name} with update() there')
    return cls


def one_line(error: BaseException) -> str:
    """``Type: message`` of an exception a user's code raised, its message on one line."""
    text = ' '.join(str(error).split())
    return f'{type(error).__name__}: {text}' if text else type(error).__name__
