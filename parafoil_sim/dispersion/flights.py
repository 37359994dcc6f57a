"""The draws of a landing-dispersion study flown twice: with the controller and without brakes.

Each draw is one drop: the model inputs of the draw, its wind (the nominal wind and profile
scaled and turned), its release point and heading, and its own sensor-noise seed. The guided
flight is :func:`parafoil_sim.guidance.flight.fly_guided` with a new controller of the
configured class in the loop; the unguided one the guided solver with no brakes
(:func:`parafoil_sim.model.guided_solver.solve_guided`, the same equations, brakes at zero).
Both landing points are taken east and north of the target through the telemetry's local
plane (:func:`parafoil_sim.model.telemetry.landing_summary`), so the guided one is exactly
what a stack reading the fix would measure, without the noise.
"""

from dataclasses import dataclass, replace
import math
from typing import Callable, Optional

import numpy as np

from ..guidance.controller import load_controller_class
from ..guidance.flight import fly_guided
from ..guidance.navigation import NavigationSettings
from ..model.geodesy import LocalTangentPlane
from ..model.guided import GuidedInputs, WindProfile
from ..model.guided_solver import solve_guided
from ..model.parameters import OpeningInputs
from ..model.telemetry import landing_summary, LandingSummary, Telemetry, TelemetrySettings
from .config import DispersionConfig, rotated, SCATTER_SPECS_BY_NAME

#: Upper end (exclusive) of the per-draw sensor-noise seeds.
NOISE_SEED_END = 2**63 - 1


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
    where = GuidedInputs(heading, wind_east, wind_north, profile)
    return Drop(inputs, where, settings)


def en_of_target(landing: Optional[LandingSummary]) -> tuple[float, float]:
    """The landing point east and north of the target, m; NaN for a drop that did not land."""
    if landing is None:
        return math.nan, math.nan
    bearing = math.radians(landing.miss_bearing_deg)
    return landing.miss_m * math.sin(bearing), landing.miss_m * math.cos(bearing)


def fly_unguided(config: DispersionConfig, drop: Drop) -> Optional[LandingSummary]:
    """The drop with no brakes, by the guided solver; its landing, or None."""
    flight = solve_guided(drop.inputs, drop.where, glide_duration_s=config.glide_duration_s)
    if not flight.landed:
        return None
    telemetry = Telemetry(drop.inputs, drop.settings, drop.where)
    return landing_summary(telemetry, flight.sample(flight.end_s), config.target)


def fly_with_controller(config: DispersionConfig, drop: Drop):
    """The drop with a new controller of the configured class in the loop."""
    s = drop.settings
    navigation = NavigationSettings(
        target_latitude_deg=config.target[0],
        target_longitude_deg=config.target[1],
        target_altitude_m=drop.inputs.ground_altitude_m,
        magnetic_declination_deg=s.magnetic_declination_deg,
        magnetic_inclination_deg=s.magnetic_inclination_deg,
    )
    controller = load_controller_class(config.controller)(navigation)
    return fly_guided(
        drop.inputs,
        controller,
        drop.where,
        drop.settings,
        control_rate_hz=config.control_rate_hz,
        glide_duration_s=config.glide_duration_s,
    )


def fly_draws(
    config: DispersionConfig,
    samples: int,
    seed: int,
    progress: Optional[Callable[[int], None]] = None,
) -> Landings:
    """Draw ``samples`` drops from ``config`` with ``seed``; fly each guided and unguided.

    The draws come first (every column, then the noise seeds) from one generator, so a run
    with fewer samples is not a prefix of one with more, but the same seed and count always
    give the same draws.
    """
    rng = np.random.default_rng(seed)
    draws = config.sample(rng, samples)
    noise_seeds = rng.integers(0, NOISE_SEED_END, size=samples)
    points = np.full((samples, 4), math.nan)
    flown_s = 0.0
    for k in range(samples):
        drop = drop_of(config, draws[k], int(noise_seeds[k]))
        guided = fly_with_controller(config, drop)
        flown_s += guided.final.time_s
        points[k, :2] = en_of_target(guided.landing)
        points[k, 2:] = en_of_target(fly_unguided(config, drop))
        if progress is not None:
            progress(1)
    return Landings(draws, noise_seeds, *points.T, flight_time_s=flown_s)
