"""GNSS velocity, magnetometer, ground track, landing target and wind profile, without ROS.

Independent values: the field vector written here from its declination, inclination and
intensity; scipy's rotation of the odometry's quaternion (no code shared with
``telemetry.body_axes``); central differences of the stepper's ground position; the exact
WGS 84 geodetic-to-ECEF transformation (``sensor_oracles.enu_m``) for the miss distance;
fresh draws of numpy's Philox for the noise.
"""

import math

import numpy as np
import pytest
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_oracles import CLAIMED_FIX_ERROR_M, enu_m, field_enu

from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import InputError, OpeningInputs
from parafoil_sim.node.drop_session import DropSession, PATH_PERIOD_S, PATH_SPACING_S
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.parameters import as_doubles, refusal, start_overrides
from parafoil_sim.node.telemetry_messages import TickMessages
from parafoil_sim.sensors.landing import LandingSummary
from parafoil_sim.sensors.settings import landing_target, TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

INPUTS = OpeningInputs(deploy_altitude_m=800.0)
PROFILE = WindProfile((0.0, 400.0, 800.0), (2.0, 6.0, 9.0), (1.0, -2.0, -5.0))
GUIDED = GuidedInputs(track_heading_deg=40.0, wind_profile=PROFILE)


def turning_states(times_s, command=(0.0, 0.8), guided=GUIDED):
    """States of a right turn in a wind profile (brakes from the start: act from t_f2)."""
    stepper = GuidedStepper(INPUTS, guided, step_s=1e-3)
    stepper.set_command(*command)
    return [stepper.advance_to(t) for t in times_s]


@pytest.mark.parametrize(
    'declination, inclination, field',
    [(3.5, 63.5, 48.4), (-14.0, -60.0, 58.0), (0.0, 0.0, 30.0), (179.0, 89.0, 65.0)],
)
def test_the_magnetometer_reads_the_field_in_the_banked_body_frame(
    declination, inclination, field
):
    settings = TelemetrySettings(
        magnetic_declination_deg=declination,
        magnetic_inclination_deg=inclination,
        magnetic_field_ut=field,
    )
    telemetry = Telemetry(INPUTS, settings, GUIDED)
    expected = field_enu(declination, inclination, field)
    banks = []
    for state in turning_states([0.0, 0.3, 1.2, 2.0, 4.0, 9.0, 20.0]):
        truth = telemetry.sample(state)
        b = np.array(truth.magnetic_field_ut)
        assert np.linalg.norm(b) == pytest.approx(field, rel=1e-12)
        # rotated back by the odometry's orientation (parafoil in map): the field in ENU
        back = Rotation.from_quat(truth.orientation_xyzw).apply(b)
        np.testing.assert_allclose(back, expected, atol=1e-9 * field)
        banks.append(abs(truth.bank_deg))
    assert max(banks) > 10.0  # banked states were checked, not only level ones


@pytest.mark.parametrize('heading_deg', [0.0, 73.0, 200.0])
def test_level_unbanked_the_reading_gives_inclination_and_magnetic_heading(heading_deg):
    declination, inclination = 3.5, 63.5
    settings = TelemetrySettings(track_heading_deg=heading_deg)
    guided = GuidedInputs(track_heading_deg=heading_deg)
    inputs = OpeningInputs(deploy_angle_deg=0.0)  # level at line stretch
    state = GuidedStepper(inputs, guided).sample()
    assert state.path_angle_rad == 0.0 and state.bank_rad == 0.0
    bx, by, bz = Telemetry(inputs, settings, guided).sample(state).magnetic_field_ut
    # body z is up: the field dips below the horizon by the inclination
    assert math.degrees(math.atan2(-bz, math.hypot(bx, by))) == pytest.approx(inclination)
    # a compass: magnetic heading = true heading - declination, from x forward, y left
    magnetic = math.degrees(math.atan2(by, bx))
    assert (magnetic + declination - heading_deg + 180.0) % 360.0 - 180.0 == pytest.approx(
        0.0, abs=1e-9
    )
    assert math.hypot(bx, by, bz) == pytest.approx(TelemetrySettings().magnetic_field_ut)


def test_gnss_velocity_is_the_time_derivative_of_the_ground_position():
    telemetry = Telemetry(INPUTS, TelemetrySettings(track_heading_deg=40.0), GUIDED)
    # central differences over 0.1 ms: truncation h^2/6 |x"'| under 1e-6 m/s even in the
    # opening's jerk (1.3e-5 m/s at 1 ms, t = 0.2 s)
    h = 1e-4
    checked = 0
    for t in (0.2, 1.3, 3.0, 8.0, 15.0, 30.0):
        before, at, after = turning_states([t - h, t, t + h])
        rate = [
            (after.east_m - before.east_m) / (2 * h),
            (after.north_m - before.north_m) / (2 * h),
            (after.altitude_m - before.altitude_m) / (2 * h),
        ]
        truth = telemetry.sample(at)
        np.testing.assert_allclose(truth.ground_velocity_enu_mps, rate, atol=1e-5)
        readings = telemetry.readings(truth, 0)
        assert readings.velocity_enu_mps == truth.ground_velocity_enu_mps  # no noise
        checked += 1
    assert checked == 6


def noisy_ticks(count=3000, **values):
    settings = DropSettings.from_values({'sensor_noise': True, 'noise_seed': 5, **values})
    session = DropSession(settings, 0.0, 0)
    return settings, [session.tick(i * 1e-3) for i in range(count)]


def test_noise_of_the_velocity_and_the_magnetometer_and_their_covariances():
    settings, ticks = noisy_ticks(gnss_velocity_noise_mps=0.3, mag_noise_ut=0.7)
    velocity = np.array(
        [
            np.subtract(t.sensors.velocity_enu_mps, t.telemetry.ground_velocity_enu_mps)
            for t in ticks
        ]
    )
    mag = np.array(
        [np.subtract(t.sensors.magnetic_field_ut, t.telemetry.magnetic_field_ut) for t in ticks]
    )
    # 3000 samples: a sample standard deviation within 10 % is over 5 standard errors
    for column in velocity.T:
        assert np.std(column) == pytest.approx(0.3, rel=0.10)
    for column in mag.T:
        assert np.std(column) == pytest.approx(0.7, rel=0.10)
    # the draws are Philox's numbers 10 to 15 of the tick, scaled
    fresh = np.random.Generator(np.random.Philox(key=5, counter=7 << 128)).standard_normal(16)
    np.testing.assert_allclose(velocity[7], 0.3 * fresh[10:13], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mag[7], 0.7 * fresh[13:16], rtol=1e-9, atol=1e-9)
    messages = TickMessages('test')
    messages.fill(ticks[7], settings)
    covariance = list(messages.fix_velocity.twist.covariance)
    assert covariance[0] == covariance[7] == covariance[14] == pytest.approx(0.09)
    assert covariance[21] == -1.0  # the angular part is not measured
    assert sum(abs(c) for i, c in enumerate(covariance) if i not in (0, 7, 14, 21)) == 0.0
    assert list(messages.mag.magnetic_field_covariance) == pytest.approx(
        [(0.7e-6) ** 2, 0, 0, 0, (0.7e-6) ** 2, 0, 0, 0, (0.7e-6) ** 2], abs=1e-30
    )
    assert messages.fix_velocity.header.frame_id == 'map'
    assert messages.mag.header.frame_id == 'parafoil'
    field = messages.mag.magnetic_field  # tesla
    assert (field.x, field.y, field.z) == pytest.approx(
        tuple(1e-6 * b for b in ticks[7].sensors.magnetic_field_ut), rel=1e-12
    )
    linear = messages.fix_velocity.twist.twist.linear
    assert (linear.x, linear.y, linear.z) == ticks[7].sensors.velocity_enu_mps


def test_without_noise_the_covariances_say_unknown():
    settings = DropSettings()
    messages = TickMessages('test')
    messages.fill(DropSession(settings, 0.0, 0).tick(0.0), settings)
    covariance = list(messages.fix_velocity.twist.covariance)
    assert covariance[21] == -1.0 and sum(abs(c) for c in covariance) == 1.0
    assert list(messages.mag.magnetic_field_covariance) == [0.0] * 9


def run_to_the_end(settings, rate_hz=100.0):
    session = DropSession(settings, 0.0, 0)
    ticks, walls = [], []
    i = 0
    while not session.finished:
        wall = i / rate_hz
        ticks.append(session.tick(wall))
        walls.append(wall)
        i += 1
    return session, ticks, np.array(walls)


def test_the_ground_track_is_at_most_2_hz_and_ends_at_the_landing_point():
    settings = DropSettings.from_values(
        {
            'deploy_altitude_m': 800.0,
            'ground_altitude_m': 650.0,
            'glide_duration_s': 600.0,
            'real_time_factor': 7.0,
            'wind_east_mps': 3.0,
        }
    )
    session, ticks, walls = run_to_the_end(settings)
    assert session.phase == 'landed'
    due = [k for k, t in enumerate(ticks) if t.path_due]
    gaps = np.diff(walls[due])
    assert np.all(gaps[:-1] >= PATH_PERIOD_S - 1e-12)  # at most 2 Hz of wall time
    assert gaps[:-1].max() < PATH_PERIOD_S + 0.011  # and at every chance (100 Hz ticks)
    assert due[-1] == len(ticks) - 1  # the last tick sends it
    points = session.track.points
    times = np.array([p.time_s for p in points])
    assert np.all(np.diff(times)[:-1] >= PATH_SPACING_S - 1e-12)
    last = ticks[-1]
    assert points[-1].position_m == (
        last.telemetry.map_x_m,
        last.telemetry.map_y_m,
        settings.inputs.ground_altitude_m,
    )
    assert points[-1].stamp_ns == last.stamp_ns
    assert (points[-1].position_m[0], points[-1].position_m[1]) == (
        session.landing.east_m,
        session.landing.north_m,
    )
    messages = TickMessages('test')
    for k in due:  # the message as the node fills it at each due tick
        messages.fill(ticks[k], settings)
        path = messages.fill_path(session.track)
    assert len(path.poses) == len(points)
    assert path.header.frame_id == 'map' and path.poses[-1].header.frame_id == 'map'
    end = path.poses[-1].pose.position
    assert (end.x, end.y, end.z) == points[-1].position_m
    q = path.poses[3].pose.orientation
    assert (q.x, q.y, q.z, q.w) == points[3].orientation_xyzw
    second = DropSession(settings, 0.0, 0)  # a new drop starts a new path
    messages.fill(second.tick(0.0), settings)
    assert len(messages.fill_path(second.track).poses) == len(second.track.points) == 1


def test_the_landing_summary_has_the_miss_and_its_bearing_from_the_target():
    lat0, lon0 = 47.397742, 8.545594
    values = {
        'deploy_altitude_m': 800.0,
        'ground_altitude_m': 720.0,
        'glide_duration_s': 600.0,
        'track_heading_deg': 300.0,
        'real_time_factor': 20.0,
    }
    plain, _, _ = run_to_the_end(DropSettings.from_values(values))
    landing = plain.landing
    assert landing.miss_m is None and 'miss_m' not in landing.as_dict()
    assert math.hypot(landing.east_m, landing.north_m) < 300.0  # where the fix claims 2 cm
    target = (47.3985, 8.5440)
    aimed, _, _ = run_to_the_end(
        DropSettings.from_values(
            {**values, 'target_latitude_deg': target[0], 'target_longitude_deg': target[1]}
        )
    )
    summary = aimed.landing
    assert summary.latitude_deg == landing.latitude_deg  # the target changes no flight
    h = 720.0
    east, north, _ = enu_m(*target, h, summary.latitude_deg, summary.longitude_deg, h)
    assert summary.miss_m == pytest.approx(math.hypot(east, north), abs=CLAIMED_FIX_ERROR_M)
    bearing = math.degrees(math.atan2(east, north)) % 360.0
    assert summary.miss_bearing_deg == pytest.approx(bearing, abs=0.01)
    assert summary.miss_m > 50.0  # the target is not the landing point
    # the deploy point's own ENU puts the target where the exact transformation does
    t_east, t_north, _ = enu_m(lat0, lon0, h, *target, h)
    assert summary.east_m - summary.miss_m * math.sin(math.radians(bearing)) == pytest.approx(
        t_east, abs=CLAIMED_FIX_ERROR_M
    )
    assert summary.north_m - summary.miss_m * math.cos(math.radians(bearing)) == pytest.approx(
        t_north, abs=CLAIMED_FIX_ERROR_M
    )
    assert LandingSummary.from_key_values(summary.key_values()) == summary  # exact reprs
    assert 'miss' in summary.text() and 'bearing' in summary.text()


def test_the_target_is_nan_for_none_and_both_or_neither():
    assert TelemetrySettings().target is None
    assert landing_target() is None
    assert TelemetrySettings(target_latitude_deg=47.0, target_longitude_deg=8.0).target == (
        47.0,
        8.0,
    )
    with pytest.raises(InputError, match='needs both'):
        DropSettings.from_values({'target_latitude_deg': 47.0})
    with pytest.raises(InputError, match='target_longitude_deg'):
        TelemetrySettings(target_latitude_deg=1.0, target_longitude_deg=181.0)
    assert refusal([Parameter('target_latitude_deg', value=math.nan)]) is None
    assert 'outside' in refusal([Parameter('target_latitude_deg', value=90.0)])
    assert refusal([Parameter('target_longitude_deg', value=math.inf)]) is not None
    (converted,) = as_doubles([Parameter('target_longitude_deg', value=8)])
    assert converted.type_ == Parameter.Type.DOUBLE and converted.value == 8.0


def test_the_wind_profile_parameters_reach_the_flight():
    values = {
        'wind_profile_altitudes_m': [0.0, 400.0, 800.0],
        'wind_profile_east_mps': [2.0, 6.0, 9.0],
        'wind_profile_north_mps': [1.0, -2.0, -5.0],
        'track_heading_deg': 40.0,
        'deploy_altitude_m': 800.0,
    }
    settings = DropSettings.from_values(values)
    assert settings.guided.wind_profile == PROFILE
    session = DropSession(settings, 0.0, 0)
    stepper = GuidedStepper(INPUTS, GUIDED, step_s=1e-3)
    for wall in (0.5, 2.0, 6.0):
        tick = session.tick(wall)
        state = stepper.advance_to(wall)
        # the same flight (the node's steps are coarser): tens of metres of shear drift
        assert (
            math.hypot(tick.sample.east_m - state.east_m, tick.sample.north_m - state.north_m)
            < 1e-3
        )
    calm = DropSession(
        DropSettings.from_values({'track_heading_deg': 40.0, 'deploy_altitude_m': 800.0}), 0.0, 0
    )
    drifted = calm.tick(6.0)
    assert (
        math.hypot(
            drifted.sample.east_m - tick.sample.east_m,
            drifted.sample.north_m - tick.sample.north_m,
        )
        > 10.0
    )


@pytest.mark.parametrize(
    'values, words',
    [
        (
            {'wind_profile_altitudes_m': [0.0, 100.0], 'wind_profile_east_mps': [1.0]},
            'one length',
        ),
        (
            {
                'wind_profile_altitudes_m': [0.0, 100.0],
                'wind_profile_east_mps': [1.0, 2.0],
                'wind_profile_north_mps': [0.0],
            },
            'one length',
        ),
    ],
)
def test_a_profile_of_unequal_lengths_is_refused_at_deploy(values, words):
    with pytest.raises(InputError, match=words) as error:
        DropSettings.from_values(values)
    assert '\n' not in str(error.value)


@pytest.mark.parametrize(
    'name, value, words',
    [
        ('wind_profile_altitudes_m', [0.0, 100.0, 100.0], 'increase strictly'),
        ('wind_profile_altitudes_m', [500.0, 100.0], 'increase strictly'),
        ('wind_profile_east_mps', [1.0, math.nan], 'not finite'),
        ('wind_profile_north_mps', [math.inf], 'not finite'),
        ('wind_profile_north_mps', 'east', 'not an array of numbers'),
    ],
)
def test_a_bad_profile_array_is_refused_when_set(name, value, words):
    (parameter,) = as_doubles([Parameter(name, value=value)])
    reason = refusal([parameter])
    assert reason is not None and words in reason and name in reason, reason
    assert '\n' not in reason


def test_profile_arrays_of_integers_or_empty_become_double_arrays():
    (ints,) = as_doubles([Parameter('wind_profile_altitudes_m', value=[0, 100])])
    assert ints.type_ == Parameter.Type.DOUBLE_ARRAY and list(ints.value) == [0.0, 100.0]
    for empty in (
        Parameter('wind_profile_east_mps', value=[]),  # rclpy: a byte array
        Parameter('wind_profile_east_mps', Parameter.Type.NOT_SET),  # -p name:=[]
    ):
        (converted,) = as_doubles([empty])
        assert converted.type_ == Parameter.Type.DOUBLE_ARRAY and list(converted.value) == []
        assert refusal([converted]) is None


def test_an_empty_profile_array_at_start_leaves_the_declared_default():
    """``-p wind_profile_altitudes_m:=[]`` reaches rclpy as no value (NOT_SET); declared from
    the override's Python value it would be a byte array, so it is left to the default."""
    overrides = start_overrides(
        [
            Parameter('wind_profile_altitudes_m', Parameter.Type.NOT_SET),
            Parameter('wind_profile_east_mps', value=[1, 2]),
            Parameter('load_mass_kg', value=250),
        ]
    )
    assert [(p.name, p.type_, p.value) for p in overrides] == [
        ('wind_profile_east_mps', Parameter.Type.DOUBLE_ARRAY, [1.0, 2.0]),
        ('load_mass_kg', Parameter.Type.DOUBLE, 250.0),
    ]
