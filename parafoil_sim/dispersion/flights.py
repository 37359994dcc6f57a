"""The draws of a landing-dispersion study flown twice: with the controller and without brakes.

Each draw is one drop: the model inputs of the draw, its wind (the nominal wind and profile
scaled and turned), its release point and heading, and its own sensor-noise seed. The guided
flight is :func:`parafoil_sim.guidance.flight.fly_guided` with a new controller of the
configured class in the loop; the unguided one the guided solver with no brakes
(:func:`parafoil_sim.model.guided_solver.solve_guided`, the same equations, brakes at zero;
the rigid body's plant with no brakes when ``descent_model`` is ``rigid_body``).
Both landing points are taken east and north of the target through the telemetry's local
plane (:func:`parafoil_sim.sensors.landing.landing_summary`), so the guided one is exactly
what a stack reading the fix would measure, without the noise.
"""

from dataclasses import dataclass, replace
import math
import numbers
import reprlib
from typing import Callable, Optional

import numpy as np

from ..cli import ConfigError
from ..cli_studies import RunPlace, StudyRunner
from ..flight_loop import Flight
from ..guidance.batch import batch_of, BatchController, NavigationBatch
from ..guidance.controller import load_controller_class, one_line
from ..guidance.flight import fly_guided, navigation_settings
from ..guidance.lockstep import fly_lockstep
from ..model.geodesy import LocalTangentPlane
from ..model.guided import GuidedInputs, WindProfile
from ..model.guided_solver import solve_guided
from ..model.parameters import InputError, OpeningInputs
from ..model.stepper import drop_end_s
from ..sensors.landing import landing_summary, LandingSummary
from ..sensors.settings import TelemetrySettings
from ..sensors.telemetry import Telemetry
from .config import DispersionConfig, rotated, SCATTER_SPECS_BY_NAME

#: Upper end (exclusive) of the per-draw sensor-noise seeds.
NOISE_SEED_END = 2**63 - 1
#: Longest advance of an unbraked plant in one call, s (each call ends exactly on its time).
UNBRAKED_STEP_S = 1000.0


@dataclass(frozen=True)
class Drop:
    """One draw, ready to fly: model inputs, air and heading, release point and target."""

    inputs: OpeningInputs
    where: GuidedInputs
    settings: TelemetrySettings


@dataclass(frozen=True)
class Landings:
    """Where the draws landed, m east and north of the target; NaN where a drop did not."""

    draws: np.ndarray  # (N, D), the columns of DispersionConfig.names
    noise_seeds: np.ndarray  # (N,)
    guided_east_m: np.ndarray
    guided_north_m: np.ndarray
    unguided_east_m: np.ndarray
    unguided_north_m: np.ndarray
    flight_time_s: float  # simulated, guided flights

    @property
    def samples(self) -> int:
        """Number of draws, N."""
        return len(self.noise_seeds)


def drop_of(config: DispersionConfig, row: np.ndarray, noise_seed: int) -> Drop:
    """The drop of one draw (a row of ``config.names``)."""
    values = dict(zip(config.names, (float(v) for v in row), strict=True))
    scatter = {s.name: values.get(s.name, s.default) for s in SCATTER_SPECS_BY_NAME.values()}
    model = {name: values[name] for name in config.model.names}
    inputs = config.model.base.replace(**model) if model else config.model.base
    nominal = config.telemetry
    scale, turn = scatter['wind_scale'], scatter['wind_rotation_deg']
    wind_east, wind_north = rotated(nominal.wind_east_mps, nominal.wind_north_mps, scale, turn)
    profile = config.wind_profile
    if len(profile):
        turned = [
            rotated(e, n, scale, turn)
            for e, n in zip(profile.east_mps, profile.north_mps, strict=True)
        ]
        profile = WindProfile(profile.altitudes_m, *zip(*turned, strict=True))
    heading = (nominal.track_heading_deg + scatter['heading_error_deg']) % 360.0
    plane = LocalTangentPlane(nominal.deploy_latitude_deg, nominal.deploy_longitude_deg)
    latitude, longitude = plane.geodetic_deg(
        scatter['release_east_error_m'], scatter['release_north_error_m'], 0.0
    )
    settings = replace(
        nominal,
        deploy_latitude_deg=latitude,
        deploy_longitude_deg=longitude,
        track_heading_deg=heading,
        wind_east_mps=wind_east,
        wind_north_mps=wind_north,
        noise_seed=int(noise_seed),
    )
    where = settings.guided_inputs(profile)
    return Drop(inputs, where, settings)


def en_of_target(landing: Optional[LandingSummary]) -> tuple[float, float]:
    """The landing point east and north of the target, m; NaN for a drop that did not land."""
    if landing is None:
        return math.nan, math.nan
    bearing = math.radians(landing.miss_bearing_deg)
    return landing.miss_m * math.sin(bearing), landing.miss_m * math.cos(bearing)


def fly_unguided(config: DispersionConfig, drop: Drop) -> Optional[LandingSummary]:
    """The drop with no brakes; its landing, or None.

    By the guided solver for the point mass, by the flight loop's plant otherwise
    (:func:`fly_plant_unbraked`).
    """
    if config.descent_model != 'point_mass':
        return fly_plant_unbraked(config, drop)
    flight = solve_guided(drop.inputs, drop.where, glide_duration_s=config.glide_duration_s)
    if not flight.landed:
        return None
    telemetry = Telemetry(drop.inputs, drop.settings, drop.where)
    return landing_summary(telemetry, flight.sample(flight.end_s), config.target)


def fly_plant_unbraked(config: DispersionConfig, drop: Drop) -> Optional[LandingSummary]:
    """The drop with no brakes on the plant of ``config.descent_model``; its landing, or None.

    Advanced to full opening plus the glide, in steps of at most :data:`UNBRAKED_STEP_S` while
    the flown t_f2 is not known yet (a reefed drop's, until disreef).
    """
    flight = Flight(drop.inputs, drop.settings, drop.where, descent_model=config.descent_model)
    plant = flight.plant
    glide_s = config.glide_duration_s
    # a reefed drop's end is infinite until disreef: read again each step
    while not plant.landed and plant.time_s < (end_s := drop_end_s(plant, glide_s)):
        plant.advance_to(min(plant.time_s + UNBRAKED_STEP_S, end_s))
    sample = plant.sample()
    return flight.landing(sample) if sample.landed else None


class ControllerError(ConfigError):
    """The configured controller failed: it raised, or returned something that is not brakes.

    The study stops, naming the controller and the problem in one line (exit 2), and writes
    nothing. A :class:`~parafoil_sim.cli.ConfigError` (one message), so that it crosses from a
    worker process to the parent whole.
    """


def users_call(spec: str, what: str, call: Callable, *arguments):
    """``call(*arguments)`` of the user's code; :class:`ControllerError` naming ``what``.

    The study stops in one line: ``controller SPEC: WHAT raised Error: message``.
    """
    try:
        return call(*arguments)
    except Exception as error:  # the user's code: whatever it raises stops the study
        raise ControllerError(f'controller {spec}: {what} raised {one_line(error)}') from None


class CheckedController:
    """A user's controller whose failures are named: what it raised, or what it returned."""

    def __init__(self, spec: str, controller) -> None:
        self.spec = spec
        self.controller = controller

    def update(self, readings):
        """The controller's command; :class:`ControllerError` if it raises or gives no brakes."""
        command = users_call(self.spec, 'update()', self.controller.update, readings)
        if not all(_is_number(getattr(command, side, None)) for side in ('left', 'right')):
            raise ControllerError(
                f'controller {self.spec}: update() returned {reprlib.repr(command)}, not'
                ' brakes (an object with numbers left and right, e.g. BrakeCommand)'
            )
        return command


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def fly_with_controller(config: DispersionConfig, drop: Drop):
    """The drop with a new controller of the configured class in the loop.

    :class:`ControllerError` when the controller raises (built or in ``update``) or commands
    what is not brakes in [0, 1].
    """
    navigation = navigation_settings(drop.settings, drop.inputs, config.descent_model)
    cls = load_controller_class(config.controller)
    controller = users_call(config.controller, f'{cls.__name__}(settings)', cls, navigation)
    try:
        return fly_guided(
            drop.inputs,
            CheckedController(config.controller, controller),
            drop.where,
            drop.settings,
            control_rate_hz=config.control_rate_hz,
            glide_duration_s=config.glide_duration_s,
            descent_model=config.descent_model,
        )
    except InputError as error:
        # the drop's inputs, air and settings were checked on reading the configuration: what
        # the loop refuses now is the controller's command (a brake outside [0, 1], NaN)
        raise ControllerError(
            f'controller {config.controller}: its command was refused: {error}'
        ) from None


def fly_draw(config: DispersionConfig, row: np.ndarray, noise_seed: int) -> tuple[float, ...]:
    """One draw flown twice: where each landed, and how long the guided flight took.

    ``(guided east, guided north, unguided east, unguided north)`` in m from the target (NaN
    for a drop that did not land), then the guided flight's simulated duration, s.
    """
    drop = drop_of(config, row, noise_seed)
    guided = fly_with_controller(config, drop)
    return draw_points(config, drop, guided.landing, guided.final.time_s)


def draw_points(
    config: DispersionConfig, drop: Drop, guided: Optional[LandingSummary], guided_end_s: float
) -> tuple[float, ...]:
    """The row of :func:`fly_draw` of a drop whose guided flight is flown: its twin flown now."""
    unguided = fly_unguided(config, drop)
    return (*en_of_target(guided), *en_of_target(unguided), guided_end_s)


class CheckedBatch:
    """A controller class's batch whose failures are named: what it raised or returned."""

    def __init__(self, spec: str, batch: BatchController) -> None:
        self.spec = spec
        self.batch = batch

    def update_batch(self, readings: NavigationBatch) -> tuple[np.ndarray, np.ndarray]:
        """The batch's brakes; :class:`ControllerError` if it raises or gives no brakes."""
        result = users_call(self.spec, 'update_batch()', self.batch.update_batch, readings)
        try:
            left, right = (np.asarray(side, dtype=float) for side in result)
            if left.shape != right.shape or left.shape != (len(readings),):
                raise ValueError
        except (TypeError, ValueError):
            raise ControllerError(
                f'controller {self.spec}: update_batch() returned {reprlib.repr(result)}, not'
                f' brakes (two arrays, left and right, of {len(readings)} numbers)'
            ) from None
        return left, right


def fly_batch(config: DispersionConfig, drops: list[Drop], cls: type) -> Optional[list]:
    """The guided flights of ``drops`` in lockstep, if ``cls`` offers ``batch``; else None.

    Each :class:`~parafoil_sim.guidance.lockstep.LockstepResult` is the flight
    :func:`fly_with_controller` gives the drop alone (:mod:`parafoil_sim.guidance.lockstep`).
    :class:`ControllerError` as there, naming ``batch`` or ``update_batch``.
    """
    navigation = [navigation_settings(d.settings, d.inputs, config.descent_model) for d in drops]
    batch = users_call(config.controller, f'{cls.__name__}.batch(settings)', batch_of, cls,
                       navigation)  # fmt: skip
    if batch is None:
        return None
    flights = [
        Flight(d.inputs, d.settings, d.where, descent_model=config.descent_model) for d in drops
    ]
    try:
        return fly_lockstep(
            flights,
            CheckedBatch(config.controller, batch),
            control_rate_hz=config.control_rate_hz,
            glide_duration_s=config.glide_duration_s,
        )
    except InputError as error:  # the command, as in fly_with_controller
        raise ControllerError(
            f'controller {config.controller}: its command was refused: {error}'
        ) from None


def fly_chunk(
    config: DispersionConfig,
    rows: np.ndarray,
    noise_seeds: np.ndarray,
    progress: Optional[Callable[[int], None]] = None,
) -> np.ndarray:
    """The draws ``rows`` with their ``noise_seeds`` flown (:func:`fly_draw`): (n, 5).

    One chunk of a study, wherever it runs (:class:`~parafoil_sim.cli_studies.StudyRunner`);
    ``progress(1)`` after each draw when given. When the controller's class offers ``batch``
    (:func:`~parafoil_sim.guidance.batch.batch_of`) the chunk's guided flights are flown in
    lockstep (:func:`fly_batch`), each then with its unguided twin; else one draw at a time.
    """
    out = np.empty((len(rows), 5))
    drops = [drop_of(config, row, int(seed)) for row, seed in zip(rows, noise_seeds, strict=True)]
    guided = fly_batch(config, drops, load_controller_class(config.controller)) if drops else None
    for k, drop in enumerate(drops):
        result = fly_with_controller(config, drop) if guided is None else guided[k]
        out[k] = draw_points(config, drop, result.landing, result.final.time_s)
        if progress is not None:
            progress(1)
    return out


def fly_draws(
    config: DispersionConfig, samples: int, seed: int, runner: Optional[StudyRunner] = None
) -> Landings:
    """Draw ``samples`` drops from ``config`` with ``seed``; fly each guided and unguided.

    The draws come first (every column, then the noise seeds) from one generator, so the
    same seed and count always give the same draws. They are flown in chunks by ``runner``
    (default: here, in chunks of one study); each draw depends only on its row and seed, so
    the landings are the same wherever and in whatever chunks they are flown.
    """
    rng = np.random.default_rng(seed)
    draws = config.sample(rng, samples)
    noise_seeds = rng.integers(0, NOISE_SEED_END, size=samples)
    runner = StudyRunner(RunPlace(chunk_size=max(samples, 1))) if runner is None else runner
    chunks = runner.map(fly_chunk, (config,), (draws, noise_seeds), samples)
    points = np.concatenate(chunks) if chunks else np.empty((0, 5))
    flown_s = 0.0
    for time_s in points[:, 4]:  # summed in draw order, as one process always did
        flown_s += float(time_s)
    return Landings(draws, noise_seeds, *points[:, :4].T, flight_time_s=flown_s)
