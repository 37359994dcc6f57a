"""The offline closed loop (guidance.flight.fly_guided): plumbing and the reference law.

The loop's plumbing against an independent path: a controller that holds one command flies
the drop the guided solver flies for the same open-loop schedule (the solver shares the law,
not the loop: steps, ticks, sensors and the command's timing are the loop's). What the
controller reads against the telemetry's truth. The reference law against doing nothing.
"""

import math

import pytest

from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import fly_guided
from parafoil_sim.guidance.homing import BrakeCommand
from parafoil_sim.guidance.navigation import NavigationSettings
from parafoil_sim.model.guided import BrakeSchedule, GuidedInputs
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

INPUTS = OpeningInputs(deploy_altitude_m=600.0)


class Hold:
    """Holds one command and keeps what it was shown."""

    def __init__(self, left: float, right: float):
        self.command = BrakeCommand(left, right)
        self.seen: list = []

    def update(self, readings):
        self.seen.append(readings)
        return self.command


def test_a_held_command_lands_where_the_solver_lands_the_same_schedule():
    settings = TelemetrySettings(wind_east_mps=3.0, wind_north_mps=-1.0)
    where = GuidedInputs(wind_east_mps=3.0, wind_north_mps=-1.0)
    flown = fly_guided(INPUTS, Hold(0.1, 0.6), settings=settings, glide_duration_s=900.0)
    solved = solve_guided(INPUTS, where, BrakeSchedule((0.0,), (0.1,), (0.6,)), 900.0)
    assert flown.landing is not None and solved.landed
    end = solved.sample(solved.end_s)
    assert math.hypot(flown.final.east_m - end.east_m, flown.final.north_m - end.north_m) < 0.5
    assert flown.final.time_s == pytest.approx(solved.end_s, abs=0.01)


def test_the_controller_reads_the_sensors_as_the_topics_carry_them():
    settings = TelemetrySettings(sensor_noise=False, track_heading_deg=40.0)
    hold = Hold(0.0, 0.0)
    fly_guided(INPUTS, hold, settings=settings, control_rate_hz=5.0, glide_duration_s=20.0)
    phases = [r.phase for r in hold.seen]
    assert phases[0] == 'initial_inflation' and phases[-1] == 'gliding'
    assert sorted(set(phases), key=phases.index) == ['initial_inflation', 'filling', 'gliding']
    times = [r.time_s for r in hold.seen]
    assert times[:3] == pytest.approx([0.0, 0.2, 0.4])
    first = hold.seen[0]
    truth = Telemetry(INPUTS, settings).sample(_first_state(settings))
    assert first.static_pressure_pa == truth.static_pressure_pa
    assert (first.latitude_deg, first.longitude_deg) == (truth.latitude_deg, truth.longitude_deg)
    field = math.sqrt(sum(b * b for b in first.magnetic_field_t))
    assert field == pytest.approx(settings.magnetic_field_ut * 1e-6, rel=1e-12)  # tesla
    speed = math.hypot(first.velocity_east_mps, first.velocity_north_mps)
    assert speed == pytest.approx(INPUTS.deploy_speed_mps * math.cos(INPUTS.deploy_angle_rad))


def _first_state(settings):
    return GuidedStepper(
        INPUTS, GuidedInputs(track_heading_deg=settings.track_heading_deg)
    ).sample()


@pytest.mark.parametrize(
    'target_en_m, wind_mps, seed',
    [
        ((300.0, 200.0), (0.0, 0.0), 1),
        ((-500.0, 600.0), (3.0, -2.0), 2),
        ((0.0, 0.0), (2.0, 2.0), 3),
    ],
)
def test_the_reference_law_lands_ten_times_closer_than_no_brakes(target_en_m, wind_mps, seed):
    """From 1000 m with sensor noise: the unguided drop glides 2 to 4 km past the target."""
    inputs = OpeningInputs(deploy_altitude_m=1000.0)
    lat, lon = Telemetry(inputs, TelemetrySettings()).geodetic_deg(*target_en_m, 0.0)
    settings = TelemetrySettings(
        sensor_noise=True, noise_seed=seed, wind_east_mps=wind_mps[0], wind_north_mps=wind_mps[1],
        target_latitude_deg=lat, target_longitude_deg=lon,
    )  # fmt: skip
    navigation = NavigationSettings(
        target_latitude_deg=lat,
        target_longitude_deg=lon,
        magnetic_declination_deg=settings.magnetic_declination_deg,
        magnetic_inclination_deg=settings.magnetic_inclination_deg,
    )
    guided = fly_guided(inputs, HomingController(navigation), settings=settings)
    unguided = fly_guided(inputs, Hold(0.0, 0.0), settings=settings)
    assert guided.landing is not None and unguided.landing is not None
    assert guided.landing.miss_m < 0.1 * unguided.landing.miss_m
