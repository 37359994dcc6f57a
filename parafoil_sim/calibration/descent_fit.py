"""Fit the descent model and the wind to a recorded flight: weighted nonlinear least squares.

The model is flown from the recorded state at the window's first bin with the recorded brakes
(the plant's own equations: the point mass of :mod:`parafoil_sim.model.guided` stepped by
the compiled engine's ``guided_advance``, or the rigid body of
:mod:`parafoil_sim.model.rigid_body`), and compared with the recorded track: the fixes
(east, north, altitude) and the ground velocities (east, north, up), each averaged over
bins of ``bin_s`` (:func:`.flight_log.observations`). The unknowns are

- the model inputs named in ``--fit`` (each inside its bounds, :func:`.fit.input_bounds`);
- the wind: east and north, one pair (a constant wind) or one per altitude band (rows of the
  model's wind profile at the bands' centres, linear between);
- the initial state: position (east, north, altitude) and ground velocity (east, north, up)
  at the first bin's time, started from the first bins' values (a fix's noise at the start
  would otherwise offset the whole track). The air velocity at the start is the ground
  velocity less the wind; the bank starts at the recorded roll when the log has one, else 0.
  The rigid body's attitude is the recorded one; its body rates are unknowns too, started
  from the gyro's: one noisy sample (0.005 rad/s on the node) whose yaw-rate error would
  turn into a heading kept for the rest of the glide (nothing restores a parafoil's heading).

Two passes of ``scipy.optimize.least_squares`` (trust region reflective, finite-difference
Jacobian): the first weighs each group of residuals (horizontal and vertical position,
horizontal and vertical velocity) by a nominal scale, the second by the RMS the first left
in it, so each group counts by its own noise. Standard errors are the square roots of the
diagonal of ``s^2 (J^T J)^-1`` at the optimum (``s^2`` the weighted residual variance), the
usual Gauss-Newton estimate for independent errors; the correlation matrix is that
covariance normalised. Errors that are not independent (a model that is not the canopy's,
gusts) make them too small: the residual RMS says how well the model carries the flight.

Identifiability is checked on the recorded brakes before the fit: without a turn (an
asymmetric brake of at least :data:`TURN_MIN`) the turn inputs are not estimable, without a
symmetric brake (both lines pulled at least :data:`SYMMETRIC_MIN`) the brake gains are not;
such inputs are left out of the fit, held at their given values and reported as not
estimable, never as fitted. Pure (numpy, scipy; no rclpy).
"""

from dataclasses import dataclass, field
import math
import time
from typing import Optional, Sequence

import numpy as np
from scipy.optimize import least_squares

from ..cli import UsageError
from ..model import compiled
from ..model.dynamics import DropConstants
from ..model.guided import GuidedInputs, WindProfile
from ..model.input_specs import WIND_LIMIT_MPS
from ..model.parameters import InputError, OpeningInputs
from ..model.rigid_body import (
    AIR_VELOCITY,
    ATTITUDE,
    attitude_quaternion,
    BODY_RATES,
    RigidConstants,
    rotation,
    TRUTH_LOAD_OFFSET,
)
from ..model.rigid_body import STATE_SIZE as RIGID_STATE_SIZE
from ..model.stepper import GLIDE_STEP_S
from .fit import input_bounds
from .flight_log import FlightLog, Observations, observations, Window

POINT_MASS = 'point_mass'
RIGID_BODY = 'rigid_body'
#: The inputs each model fits by default (issue 29).
DEFAULT_FIT: dict[str, tuple[str, ...]] = {
    POINT_MASS: (
        'lift_area_full_ratio',
        'drag_area_full_ratio',
        'max_bank_deg',
        'bank_time_constant_s',
        'brake_drag_gain',
        'brake_lift_gain',
    ),
    RIGID_BODY: ('CL0', 'CD0', 'CLds', 'CDds', 'Cnda', 'Cnr'),
}
#: Inputs that only a turn shows, by model.
TURN_INPUTS: dict[str, tuple[str, ...]] = {
    POINT_MASS: ('max_bank_deg', 'bank_time_constant_s'),
    RIGID_BODY: ('Cnda', 'Cnr', 'Clda', 'Clp', 'CYb'),
}
#: Inputs that only a symmetric brake shows, by model.
BRAKE_INPUTS: dict[str, tuple[str, ...]] = {
    POINT_MASS: ('brake_drag_gain', 'brake_lift_gain'),
    RIGID_BODY: ('CLds', 'CDds'),
}
#: A flight plan that makes every input identifiable (docs/calibration.md), 150 s of glide:
#: rows ``(time s, left, right)``, each held until the next (the tests and the benchmark fly
#: it from line stretch, a command acting from full opening): straight,
#: half right, straight, half left, straight, half symmetric, straight, full right, full
#: symmetric, straight.
FLIGHT_PLAN: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.0),
    (15.0, 0.0, 0.5),
    (35.0, 0.0, 0.0),
    (45.0, 0.5, 0.0),
    (65.0, 0.0, 0.0),
    (75.0, 0.5, 0.5),
    (95.0, 0.0, 0.0),
    (105.0, 0.0, 1.0),
    (118.0, 1.0, 1.0),
    (135.0, 0.0, 0.0),
)
#: Smallest |right - left| that counts as a turn in the window.
TURN_MIN = 0.05
#: Smallest min(left, right) that counts as a symmetric brake in the window.
SYMMETRIC_MIN = 0.05
#: A correlation above this between two fitted inputs is warned about.
CORRELATION_WARNING = 0.95
#: Default width of the bins the measurements are averaged over, s.
DEFAULT_BIN_S = 0.2
DEFAULT_MAX_EVALUATIONS = 2000
#: Relative finite-difference step of the Jacobian (the fixed-step model is smooth to ~1e-12).
DIFF_STEP = 1e-6
#: The first pass's nominal scales: position m (horizontal, vertical), velocity m/s (same).
NOMINAL_SCALES = (1.0, 1.0, 0.1, 0.1)
#: Names of the initial-state unknowns, by model: position and ground velocity; for the
#: rigid body also its body rates (forward, right, down), started from the gyro's.
STATE_NAMES: dict[str, tuple[str, ...]] = {
    POINT_MASS: ('east_m', 'north_m', 'altitude_m', 'east_mps', 'north_mps', 'up_mps'),
    RIGID_BODY: (
        'east_m',
        'north_m',
        'altitude_m',
        'east_mps',
        'north_mps',
        'up_mps',
        'p_radps',
        'q_radps',
        'r_radps',
    ),
}
#: Scale of each initial-state unknown: 10 m, 1 m/s, 0.01 rad/s (the gyro's noise is 0.005).
STATE_SCALES = {'m': 10.0, 'mps': 1.0, 'radps': 0.01}
#: The model time of the window's start after t_f2, s: the glide's law holds from t_f2 on.
_GLIDE_OFFSET_S = 1.0


@dataclass(frozen=True)
class Estimate:
    """One fitted value and its standard error (None where the Jacobian does not give one)."""

    value: float
    std_error: Optional[float]

    def as_dict(self) -> dict:
        """``{'value': ..., 'std_error': ...}``, as the ``--json`` record holds it."""
        return {'value': self.value, 'std_error': self.std_error}


@dataclass(frozen=True)
class WindBand:
    """The wind at one altitude (a constant wind: one band at the window's mean altitude)."""

    altitude_m: float
    east: Estimate
    north: Estimate


@dataclass(frozen=True)
class FittedTrack:
    """The model flown with the fitted values, at the observations' times."""

    position_time_s: np.ndarray
    position_enu_m: np.ndarray
    velocity_time_s: np.ndarray
    velocity_enu_mps: np.ndarray


@dataclass(frozen=True)
class DescentFit:
    """The outcome of a descent fit, converged or not (``converged``, ``message``)."""

    model: str
    source: str
    window: Window
    inputs: OpeningInputs  # the fitted model (held inputs as given)
    start: OpeningInputs  # before the fit
    estimates: dict[str, Estimate]
    not_estimable: dict[str, str]
    wind: tuple[WindBand, ...]
    initial_state: dict[str, Estimate]
    correlation_names: tuple[str, ...]
    correlation: np.ndarray
    residual_rms: dict[str, float]
    points: int
    unknowns: int
    warnings: tuple[str, ...]
    converged: bool
    message: str
    evaluations: int
    seconds: float
    observed: Observations
    fitted: FittedTrack
    held: dict[str, float] = field(default_factory=dict)

    @property
    def wind_profile(self) -> Optional[WindProfile]:
        """The fitted wind as the model's profile (None for a constant wind)."""
        if len(self.wind) < 2:
            return None
        return WindProfile(
            tuple(b.altitude_m for b in self.wind),
            tuple(b.east.value for b in self.wind),
            tuple(b.north.value for b in self.wind),
        )

    def as_dict(self) -> dict:
        """The ``--json`` record of ``calibrate_descent``."""
        mean_e = float(np.mean([b.east.value for b in self.wind]))
        mean_n = float(np.mean([b.north.value for b in self.wind]))
        wind = {'east_mps': mean_e, 'north_mps': mean_n}
        if len(self.wind) == 1:
            wind['east_std_error_mps'] = self.wind[0].east.std_error
            wind['north_std_error_mps'] = self.wind[0].north.std_error
        wind['bands'] = [
            {
                'altitude_m': b.altitude_m,
                'east_mps': b.east.value,
                'north_mps': b.north.value,
                'east_std_error_mps': b.east.std_error,
                'north_std_error_mps': b.north.std_error,
            }
            for b in self.wind
        ]
        return {
            'model': self.model,
            'source': self.source,
            'estimates': {name: e.as_dict() for name, e in self.estimates.items()},
            'not_estimable': dict(self.not_estimable),
            'wind': wind,
            'initial_state': {name: e.as_dict() for name, e in self.initial_state.items()},
            'correlation': {
                'names': list(self.correlation_names),
                'matrix': [[_finite(x) for x in row] for row in self.correlation.tolist()],
            },
            'residuals': {**self.residual_rms, 'points': self.points, 'unknowns': self.unknowns},
            'window': {
                'from_s': self.window.from_s,
                'to_s': self.window.to_s,
                'duration_s': self.window.to_s - self.window.from_s,
            },
            'held': dict(self.held),
            'warnings': list(self.warnings),
            'converged': self.converged,
            'message': self.message,
            'evaluations': self.evaluations,
            'seconds': self.seconds,
        }


def _finite(x: float) -> Optional[float]:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Identifiability:
    """What the window's brakes can show: the inputs left out and why, the warnings."""

    left_out: dict[str, str]
    warnings: tuple[str, ...]


def identifiability(model: str, names: Sequence[str], brakes: np.ndarray) -> Identifiability:
    """Which of ``names`` the window's brakes ``(left, right)`` rows cannot identify."""
    left_out: dict[str, str] = {}
    warnings = []
    turn = float(np.max(np.abs(brakes[:, 1] - brakes[:, 0]))) if len(brakes) else 0.0
    symmetric = float(np.max(np.minimum(brakes[:, 0], brakes[:, 1]))) if len(brakes) else 0.0
    for inputs, shown, least, what in (
        (TURN_INPUTS[model], turn, TURN_MIN, 'no turn in the window (|right - left| reaches'),
        (
            BRAKE_INPUTS[model],
            symmetric,
            SYMMETRIC_MIN,
            'no symmetric brake in the window (min(left, right) reaches',
        ),
    ):
        asked = [n for n in names if n in inputs]
        if asked and shown < least:
            why = f'{what} {shown:.3g}, under {least:g})'
            for name in asked:
                left_out[name] = why
            warnings.append(
                f'{", ".join(asked)} not estimable: {why}; held at their given values and'
                ' not reported as fitted'
            )
    return Identifiability(left_out, tuple(warnings))


class _Flight:
    """A model flown from a state through the window with the recorded brakes (a base).

    From the first output time (the initial state's) to the last; the events are the output
    times and the brake changes between them, in seconds from the start.
    """

    def __init__(self, log: FlightLog, times_s: np.ndarray) -> None:
        self.engine = compiled.engine()
        brake_time_s, brakes = log.brake_time_s, log.brakes
        start, end = float(times_s[0]), float(times_s[-1])
        self.attitude_rad, self.rates_frd_radps = log.attitude_at(start)
        inside = (brake_time_s > start) & (brake_time_s < end)
        self.times = np.unique(np.concatenate([times_s, brake_time_s[inside]])) - start
        self.outputs = np.searchsorted(self.times, times_s - start)
        commands = {
            float(t - start): tuple(b)
            for t, b in zip(brake_time_s[inside], brakes[inside], strict=True)
        }
        first = np.searchsorted(brake_time_s, start, side='right') - 1
        command = tuple(brakes[first]) if first >= 0 else (0.0, 0.0)
        # the brakes held over the leg to each event: a command acts from its time on
        self.left, self.right = np.empty(len(self.times)), np.empty(len(self.times))
        for k, tau in enumerate(self.times):
            self.left[k], self.right[k] = command
            command = commands.get(float(tau), command)

    def fly(self, inputs: OpeningInputs, wind: WindProfile, state: np.ndarray) -> np.ndarray:
        """Position (E, N, h) and ground velocity (E, N, up) at each output time, (n, 6).

        ``state`` is the position and ground velocity (ENU) at the first output time, then
        the model's own (:data:`STATE_NAMES`). The flight through the events is one compiled
        call (:func:`.fleet.point_mass_track`, :func:`.fleet.rigid_track`).
        """
        g = GuidedInputs(wind_profile=wind).constants(inputs)
        east, north, h, ve, vn, vu = (float(x) for x in state[:6])
        we, wn, _, _ = self.engine.wind_at(h, self.engine.wind_layer(h, vu, g), g)
        begin = self.start(inputs, g, (east, north, h), (ve - we, vn - wn, vu), state[6:])
        out = np.empty((len(self.times), 6))
        self.track(begin + self.times, out)
        return out[self.outputs]


class _PointMassFlight(_Flight):
    """The point mass of guided_descent.md, its bank starting at the recorded roll."""

    def start(self, inputs, g, position, air, rest) -> float:
        """Set the state from the position and the air velocity (ENU); the model's start time."""
        self.c, self.g = DropConstants.from_inputs(inputs), g
        ae, an, au = air
        v = math.sqrt(ae * ae + an * an + au * au)
        self.y = (
            v,
            math.atan2(-au, math.hypot(ae, an)),
            math.atan2(ae, an),
            position[2],
            position[0],
            position[1],
            float(self.attitude_rad[0]),
            0.0,
        )
        self.t = self.c.t_f2_s + _GLIDE_OFFSET_S
        return self.t

    def track(self, targets: np.ndarray, out: np.ndarray) -> None:
        """Fly through ``targets`` (model time, s): position and ground velocity to ``out``."""
        self.engine.point_mass_track(
            self.t, self.y, self.c, self.g, targets, self.left, self.right, GLIDE_STEP_S, out
        )


class _RigidBodyFlight(_Flight):
    """The rigid body of rigid_body.md, from the recorded attitude and body rates.

    The fixes and velocities are the load W's: the body's O starts W's offset above the
    recorded position, its velocity through the air in body axes is the recorded ground
    velocity less the wind, and the model's W is compared with the recording.
    """

    def start(self, inputs, g, position, air, rates) -> float:
        """Set the state from W's position, the air velocity (ENU) and the body rates (FRD).

        Returns the start time, 0.
        """
        e = self.engine
        self.c, self.g = RigidConstants.from_inputs(inputs), g
        attitude = attitude_quaternion(*(float(a) for a in self.attitude_rad))
        rot = rotation(*attitude)
        north_v, east_v, down_v = air[1], air[0], -air[2]
        y = np.zeros(RIGID_STATE_SIZE)
        y[ATTITUDE] = attitude
        y[AIR_VELOCITY] = (  # R' v, body axes
            rot[0] * north_v + rot[3] * east_v + rot[6] * down_v,
            rot[1] * north_v + rot[4] * east_v + rot[7] * down_v,
            rot[2] * north_v + rot[5] * east_v + rot[8] * down_v,
        )
        y[BODY_RATES] = rates
        offset = e.rigid_truth(y, self.c, g, 0.0, 0.0)[TRUTH_LOAD_OFFSET]
        y[0], y[1] = position[1] - offset[0], position[0] - offset[1]
        y[2] = position[2] + offset[2]
        self.y, self.t = y, 0.0
        return 0.0

    def track(self, targets: np.ndarray, out: np.ndarray) -> None:
        """Fly through ``targets`` (s): W's position and ground velocity to ``out``."""
        self.engine.rigid_track(
            self.t, self.y, self.c, self.g, targets, self.left, self.right, GLIDE_STEP_S, out
        )


FLIGHTS = {POINT_MASS: _PointMassFlight, RIGID_BODY: _RigidBodyFlight}


class _Problem:
    """The unknowns as one vector: model inputs, wind rows, initial state."""

    def __init__(self, model, names, start, held, obs, log, wind_bands):
        self.model, self.names, self.start, self.obs = model, tuple(names), start, obs
        self.held = held
        alt = obs.position_enu_m[:, 2]
        low, high = float(np.min(alt)), float(np.max(alt))
        if wind_bands == 1 or high - low <= 0.0:
            self.wind_altitudes = np.array([0.5 * (low + high)])
        else:
            width = (high - low) / wind_bands
            self.wind_altitudes = low + width * (np.arange(wind_bands) + 0.5)
        values = start.as_dict()
        x_inputs = np.array([values[n] for n in self.names])
        lo_in, hi_in = input_bounds(self.names, values)
        n_wind = len(self.wind_altitudes)
        times = np.unique(np.concatenate([obs.position_time_s, obs.velocity_time_s]))
        self.pos_index = np.searchsorted(times, obs.position_time_s)
        self.vel_index = np.searchsorted(times, obs.velocity_time_s)
        self.flight = FLIGHTS[model](log, times)
        # the initial state as offsets from the first bins (so that the altitude, of order
        # 1000 m, does not set the step tolerance of every unknown)
        self.state_names = STATE_NAMES[model]
        n_state = len(self.state_names)
        base = [obs.position_enu_m[0], obs.velocity_enu_mps[0]]
        if model == RIGID_BODY:  # the gyro at the start: one noisy sample, so fitted from it
            base.append(self.flight.rates_frd_radps)
        self.state_base = np.concatenate(base)
        self.x0 = np.concatenate(
            [np.clip(x_inputs, lo_in, hi_in), np.zeros(2 * n_wind), np.zeros(n_state)]
        )
        self.lower = np.concatenate(
            [lo_in, np.full(2 * n_wind, -WIND_LIMIT_MPS), np.full(n_state, -np.inf)]
        )
        self.upper = np.concatenate(
            [hi_in, np.full(2 * n_wind, WIND_LIMIT_MPS), np.full(n_state, np.inf)]
        )
        self.scale = np.concatenate(
            [
                np.where(x_inputs != 0.0, np.abs(x_inputs), 1.0),
                np.ones(2 * n_wind),
                [STATE_SCALES[n.rsplit('_', 1)[1]] for n in self.state_names],
            ]
        )
        self.weights = np.array(NOMINAL_SCALES)
        self.evaluations = 0

    @property
    def size(self) -> int:
        return len(self.x0)

    def split(self, x: np.ndarray):
        n, w = len(self.names), len(self.wind_altitudes)
        return x[:n], x[n : n + w], x[n + w : n + 2 * w], x[n + 2 * w :]

    def inputs(self, x: np.ndarray) -> OpeningInputs:
        fitted, _, _, _ = self.split(x)
        return self.start.replace(**{n: float(v) for n, v in zip(self.names, fitted, strict=True)})

    def wind(self, x: np.ndarray) -> WindProfile:
        _, east, north, _ = self.split(x)
        if len(east) == 1:
            # one row: that constant wind (guided_descent.md)
            return WindProfile((float(self.wind_altitudes[0]),), (east[0],), (north[0],))
        return WindProfile(tuple(self.wind_altitudes), tuple(east), tuple(north))

    def track(self, x: np.ndarray) -> np.ndarray:
        return self.flight.fly(self.inputs(x), self.wind(x), self.state_base + self.split(x)[3])

    def groups(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """Raw residuals by group: horizontal, vertical position; horizontal, vertical velocity."""
        track = self.track(x)
        dp = track[self.pos_index, :3] - self.obs.position_enu_m
        dv = track[self.vel_index, 3:] - self.obs.velocity_enu_mps
        return dp[:, :2].ravel(), dp[:, 2], dv[:, :2].ravel(), dv[:, 2]

    def residuals(self, x: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        parts = self.groups(x)
        return np.concatenate([p / w for p, w in zip(parts, self.weights, strict=True)])


def fit_descent(
    log: FlightLog,
    window: Window,
    names: Sequence[str],
    start: OpeningInputs,
    model: str = POINT_MASS,
    wind_bands: int = 1,
    bin_s: float = DEFAULT_BIN_S,
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS,
    held: Optional[dict] = None,
) -> DescentFit:
    """Fit ``names`` (model inputs), the wind and the initial state to ``log`` in ``window``.

    ``start`` holds every input (the fixed ones and the fitted ones' starting values).
    Raises :class:`UsageError` for a window with too few points for the unknowns.
    """
    began = time.perf_counter()
    obs = observations(log, window, bin_s)
    in_window = log.brakes_at(
        np.concatenate([[window.from_s], log.brake_time_s[window.holds(log.brake_time_s)]])
    )
    ident = identifiability(model, names, in_window)
    fitted_names = [n for n in names if n not in ident.left_out]
    problem = _Problem(model, fitted_names, start, held or {}, obs, log, wind_bands)
    points = 3 * len(obs.position_time_s) + 3 * len(obs.velocity_time_s)
    if points <= problem.size:
        raise UsageError(
            f'the window holds {points} measurements (bins of {bin_s:g} s) for {problem.size}'
            ' unknowns: too few points for the inputs asked'
        )
    try:
        first = _solve(problem, problem.x0, max_evaluations)
        parts = problem.groups(first.x)
        problem.weights = np.array(
            [
                max(float(np.sqrt(np.mean(p**2))), 1e-6 * w)
                for p, w in zip(parts, NOMINAL_SCALES, strict=True)
            ]
        )
        result = _solve(problem, first.x, max(1, max_evaluations - problem.evaluations))
    except InputError as error:
        raise UsageError(f"the fit left the model inputs' domain: {error}") from None
    covariance = _covariance(result.jac, 2.0 * result.cost / max(points - problem.size, 1))
    errors = np.sqrt(np.where(np.diag(covariance) >= 0.0, np.diag(covariance), np.nan))
    fitted_inputs = problem.inputs(result.x)
    values = fitted_inputs.as_dict()
    state_names = problem.state_names
    all_names = [*fitted_names, *_wind_names(problem), *(f'initial_{n}' for n in state_names)]
    estimates = {n: Estimate(values[n], _finite(errors[k])) for k, n in enumerate(fitted_names)}
    _, east, north, state = problem.split(result.x)
    n_in, n_w = len(fitted_names), len(east)
    wind = tuple(
        WindBand(
            float(problem.wind_altitudes[k]),
            Estimate(float(east[k]), _finite(errors[n_in + k])),
            Estimate(float(north[k]), _finite(errors[n_in + n_w + k])),
        )
        for k in range(n_w)
    )
    initial = {
        name: Estimate(
            float(problem.state_base[k] + state[k]), _finite(errors[n_in + 2 * n_w + k])
        )
        for k, name in enumerate(state_names)
    }
    with np.errstate(invalid='ignore', divide='ignore'):
        correlation = covariance / np.outer(errors, errors)
    warnings = list(ident.warnings)
    for i in range(n_in):
        for j in range(i + 1, n_in):
            rho = correlation[i, j]
            if math.isfinite(rho) and abs(rho) > CORRELATION_WARNING:
                warnings.append(
                    f'{fitted_names[i]} and {fitted_names[j]} are correlated ({rho:.3f}): the'
                    ' window barely tells them apart'
                )
    track = problem.track(result.x)
    raw = problem.groups(result.x)
    rms = {
        'position_rms_m': _rms(np.concatenate([raw[0], raw[1]])),
        'horizontal_position_rms_m': _rms(raw[0]),
        'vertical_position_rms_m': _rms(raw[1]),
        'velocity_rms_mps': _rms(np.concatenate([raw[2], raw[3]])),
        'horizontal_velocity_rms_mps': _rms(raw[2]),
        'vertical_velocity_rms_mps': _rms(raw[3]),
    }
    return DescentFit(
        model=model,
        source=log.source,
        window=window,
        inputs=fitted_inputs,
        start=start,
        estimates=estimates,
        not_estimable=dict(ident.left_out),
        wind=wind,
        initial_state=initial,
        correlation_names=tuple(all_names),
        correlation=correlation,
        residual_rms=rms,
        points=points,
        unknowns=problem.size,
        warnings=tuple(warnings),
        converged=bool(result.status > 0),
        message=str(result.message),
        evaluations=problem.evaluations,
        seconds=time.perf_counter() - began,
        observed=obs,
        fitted=FittedTrack(
            obs.position_time_s,
            track[problem.pos_index, :3],
            obs.velocity_time_s,
            track[problem.vel_index, 3:],
        ),
        held=dict(held or {}),
    )


def _wind_names(problem: _Problem) -> list[str]:
    if len(problem.wind_altitudes) == 1:
        return ['wind_east_mps', 'wind_north_mps']
    n = len(problem.wind_altitudes)
    return [f'wind_east_mps[{k}]' for k in range(n)] + [f'wind_north_mps[{k}]' for k in range(n)]


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def _solve(problem: _Problem, x0: np.ndarray, max_evaluations: int):
    return least_squares(
        problem.residuals,
        np.clip(x0, problem.lower, problem.upper),
        jac='2-point',
        bounds=(problem.lower, problem.upper),
        x_scale=problem.scale,
        diff_step=DIFF_STEP,
        method='trf',
        max_nfev=max_evaluations,
    )


def _covariance(jac: np.ndarray, variance: float) -> np.ndarray:
    """``variance (J^T J)^-1`` by the pseudo-inverse (NaN where J has no rank)."""
    jtj = jac.T @ jac
    try:
        return variance * np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        return np.full(jtj.shape, np.nan)
