"""The guided descent on the offline command lines: options, the two CSV inputs, the landing.

``simulate_opening`` takes every input of the guided descent as an option named like its
parameter (``--max-bank-deg``, ``--ground-altitude-m``, ``--track-heading-deg``,
``--wind-east-mps``, ...), a brake schedule ``--brakes FILE.csv`` (columns ``time_s``,
``left``, ``right``; each row holds until the next) and a wind profile ``--wind-profile
FILE.csv`` (columns ``altitude_m``, ``east_mps``, ``north_mps``). A file with a missing
column, a cell that is not a number or a row that breaks a rule is refused with a message
that names the file, the row and the rule (exit 2, as for any bad input); the readers are
:mod:`parafoil_sim.guided_files`.
"""

import argparse
import dataclasses
import math
from pathlib import Path
from typing import Any, Optional

from ..cli import option_name
from ..guidance.controller import HomingController
from ..guidance.flight import fly_guided, navigation_settings
from ..guided_files import read_brakes, read_wind_profile
from ..model.guided import BrakeSchedule, GuidedInputs, WindProfile
from ..model.guided_solver import GuidedFlight
from ..model.input_specs import DESCENT_MODEL_DEFAULT, WIND_SPECS_BY_NAME
from ..model.parameters import InputError, OpeningInputs
from ..model_options import add_spec_options, number
from ..sensors.landing import landing_summary
from ..sensors.settings import TARGET_SPECS_BY_NAME, TELEMETRY_SPECS_BY_NAME, TelemetrySettings
from ..sensors.telemetry import Telemetry

#: The telemetry settings that shape the flight or its position, as options.
POSITION_NAMES = (
    'track_heading_deg',
    'wind_east_mps',
    'wind_north_mps',
    'deploy_latitude_deg',
    'deploy_longitude_deg',
)
TARGET_NAMES = ('target_latitude_deg', 'target_longitude_deg')


def add_guided_options(parser: argparse.ArgumentParser) -> None:
    """Add the guided descent's options in their own group."""
    group = parser.add_argument_group('guided descent (docs/steering.md)')
    specs = {**TELEMETRY_SPECS_BY_NAME, **WIND_SPECS_BY_NAME}  # the wind's bound: the model's
    add_spec_options(group, [specs[n] for n in POSITION_NAMES])
    for name in TARGET_NAMES:
        group.add_argument(
            option_name(name),
            dest=name,
            type=str,
            default=None,
            metavar='X',
            help='landing target, deg; with both, --json gives miss_m and miss_bearing_deg',
        )
    group.add_argument(
        '--brakes',
        type=Path,
        metavar='FILE.csv',
        help='brake schedule: columns time_s, left, right (each row holds until the next)',
    )
    group.add_argument(
        '--guided',
        action='store_true',
        help='fly the reference guidance law (docs/guidance.md) to the target, 10 Hz, with '
        "the node's sensor noise (seed 0); needs the target, excludes --brakes",
    )
    group.add_argument(
        '--wind-profile',
        type=Path,
        metavar='FILE.csv',
        help='wind by altitude: columns altitude_m, east_mps, north_mps (replaces the '
        'constant wind)',
    )


def _given(args: argparse.Namespace, names) -> dict[str, float]:
    return {n: number(n, getattr(args, n)) for n in names if getattr(args, n) is not None}


def guided_setup(args: argparse.Namespace):
    """``(GuidedInputs, BrakeSchedule, TelemetrySettings, target or None)`` from the options."""
    position = TelemetrySettings(**_given(args, POSITION_NAMES))
    profile = read_wind_profile(args.wind_profile) if args.wind_profile else WindProfile()
    guided = position.guided_inputs(profile)
    brakes = read_brakes(args.brakes) if args.brakes else BrakeSchedule()
    target = _given(args, TARGET_NAMES)
    if len(target) == 1:
        raise InputError('a target needs both --target-latitude-deg and --target-longitude-deg')
    for name, value in target.items():  # NaN is no target only as the default: given, refused
        TARGET_SPECS_BY_NAME[name].check(value)
    pair = (target['target_latitude_deg'], target['target_longitude_deg']) if target else None
    if args.guided:
        if pair is None:
            raise InputError('--guided needs --target-latitude-deg and --target-longitude-deg')
        if args.brakes:
            raise InputError('--guided flies its own brakes: give it or --brakes, not both')
    return guided, brakes, position, pair


def guided_brakes(
    inputs: OpeningInputs,
    where: GuidedInputs,
    position: TelemetrySettings,
    target: tuple[float, float],
    glide_duration_s: float,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> BrakeSchedule:
    """The brakes the reference law commands on this drop, as a schedule (``--guided``).

    The law flies the plant of ``descent_model`` (:func:`parafoil_sim.model.plant.make_plant`).
    """
    settings = dataclasses.replace(
        position, sensor_noise=True, target_latitude_deg=target[0], target_longitude_deg=target[1]
    )
    navigation = navigation_settings(settings, inputs, descent_model)
    flight = fly_guided(
        inputs, HomingController(navigation), where, settings,
        glide_duration_s=glide_duration_s, descent_model=descent_model,
    )  # fmt: skip
    return flight.commands


def landing_keys(
    flight: GuidedFlight, telemetry: Telemetry, target: Optional[tuple[float, float]]
) -> dict[str, Any]:
    """The ``landing`` object of ``--json`` and the final heading and ground position.

    ``landing`` is None for a drop that did not land; ``miss_m`` and ``miss_bearing_deg``
    (from the target to the landing point, clockwise from north) only with a target.
    """
    end = flight.end_s
    _, _, psi, _, east, north, _, _ = (float(x) for x in flight.state(end))
    final = {
        'final_heading_deg': math.degrees(psi) % 360.0,
        'final_east_m': east,
        'final_north_m': north,
    }
    if not flight.landed:
        return {'landing': None, **final}
    landing = landing_summary(telemetry, flight.sample(end), target).as_dict()
    return {'landing': landing, **final}


def final_figures(flight: GuidedFlight) -> dict[str, Any]:
    """The summary's end-of-drop figures from the guided flight.

    For a braked or sheared drop, whose end differs from the vertical-plane solver's.
    """
    end = flight.end_s
    v, theta, _, h, _, _, _, _ = (float(x) for x in flight.state(end))
    return {
        'final_time_s': end,
        'final_speed_mps': v,
        'final_path_angle_deg': math.degrees(theta),
        'final_altitude_m': h,
        'landed': flight.landed,
    }
