"""Out of process: the installed opening_node's fix_velocity, mag, path and landing on a real drop.

A drop in a wind profile, with a landing target, started by the installed ``deploy --wait``
(which must print the landing summary) and flown to touchdown on a raised ground. The checks
use values that share no code with the node: the field vector written from its declination,
inclination and intensity, scipy's rotation of the odometry's quaternion, central differences
of the fix converted to ENU by the exact WGS 84 transformation, and the guided solver (the
offline model) for the landing point.
"""

import math
import signal

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Path
from node_helpers import DATA_QOS, deploy_while_spinning, NodeProcess, stamp_ns, watching
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import MagneticField, NavSatFix
from sensor_oracles import CLAIMED_FIX_ERROR_M, enu_m, field_enu
from suite_groups import ROS_GRAPH

from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.sensors.landing import LandingSummary
from parafoil_sim.sensors.settings import TelemetrySettings

pytestmark = ROS_GRAPH

NS = '/gnc'
NODE = f'{NS}/parafoil_opening'
RTF = 4.0
LAT0, LON0 = 47.397742, 8.545594
GROUND_M = 450.0
TARGET = (47.3990, 8.5470)
PROFILE = {
    'wind_profile_altitudes_m': [400.0, 480.0, 530.0],
    'wind_profile_east_mps': [1.0, 4.0, 6.0],
    'wind_profile_north_mps': [0.0, -2.0, -3.0],
}
SETTINGS = {
    'real_time_factor': RTF,
    'glide_duration_s': 600.0,
    'ground_altitude_m': GROUND_M,
    'track_heading_deg': 60.0,
    'magnetic_declination_deg': -7.0,
    'magnetic_inclination_deg': 58.0,
    'magnetic_field_ut': 51.0,
}


@pytest.fixture(scope='module')
def node(venv_bin, tmp_path_factory):
    process = NodeProcess(venv_bin, tmp_path_factory.mktemp('gnc'), '-r', f'__ns:={NS}')
    try:
        process.wait_ready()
        yield process
    finally:
        assert process.stop(signal.SIGINT) == 0, process.output()
    assert 'Traceback' not in process.stderr()


@pytest.fixture(scope='module')
def flown(node, venv_bin):
    with watching(NS, 'gnc_test') as graph:
        received = {name: [] for name in ('fix', 'fix_velocity', 'mag', 'path', 'landing')}
        types = {
            'fix': NavSatFix,
            'fix_velocity': TwistWithCovarianceStamped,
            'mag': MagneticField,
            'path': Path,
            'landing': DiagnosticArray,
        }
        subscriptions = [
            graph.node.create_subscription(types[n], f'{NS}/{n}', received[n].append, DATA_QOS)
            for n in received
        ]
        assert graph.spin_until(
            lambda: all(s.get_publisher_count() > 0 for s in subscriptions), 10.0
        )
        # refused when set: altitudes that do not increase; at deploy: lengths that differ
        bad = graph.set_parameters(NODE, wind_profile_altitudes_m=[0.0, 100.0, 50.0])
        assert not bad.result.successful and 'increase strictly' in bad.result.reason
        result = graph.set_parameters(NODE, **SETTINGS, wind_profile_altitudes_m=[0.0, 1.0])
        assert result.result.successful, result.result.reason
        refused = graph.trigger(f'{NS}/deploy')
        assert not refused.success and 'one length' in refused.message, refused.message
        result = graph.set_parameters(NODE, **PROFILE)
        assert result.result.successful, result.result.reason
        rec = graph.recording
        rec.clear()
        args = ('--node', NODE, '--wait', '--timeout-s', '30')
        target = (
            '--target-latitude-deg',
            str(TARGET[0]),
            '--target-longitude-deg',
            str(TARGET[1]),
        )
        client = deploy_while_spinning(graph, venv_bin, *args, *target, timeout_s=120.0)
        assert graph.spin_until(lambda: received['landing'] and rec.phases[-1:] == ['landed'], 10)
        graph.spin_until(lambda: len(received['mag']) == len(rec.odometry), 5.0)
        yield client, rec, received


def test_deploy_wait_prints_the_landing_summary_with_the_miss(flown):
    client, rec, received = flown
    assert client.returncode == 0, client.stderr
    assert rec.phases == ['initial_inflation', 'filling', 'gliding', 'landed']
    lines = client.stdout.splitlines()
    assert lines[-2].startswith('drop ended: landed;'), client.stdout
    (status,) = received['landing'][-1].status
    summary = LandingSummary.from_key_values((kv.key, kv.value) for kv in status.values)
    assert lines[-1] == f'landing: {summary.text()}'
    assert 'miss' in lines[-1] and 'bearing' in lines[-1]
    # the landing is the last odometry and fix of the drop, on the ground
    last = rec.odometry[-1].pose.pose.position
    assert (summary.east_m, summary.north_m) == (last.x, last.y)
    assert last.z == GROUND_M
    fix = received['fix'][-1]
    assert (summary.latitude_deg, summary.longitude_deg) == (fix.latitude, fix.longitude)
    assert stamp_ns(received['landing'][-1].header.stamp) == stamp_ns(fix.header.stamp)
    # the miss distance and bearing from the target: the exact WGS 84 transformation
    east, north, _ = enu_m(*TARGET, GROUND_M, fix.latitude, fix.longitude, GROUND_M)
    assert summary.miss_m == pytest.approx(math.hypot(east, north), abs=CLAIMED_FIX_ERROR_M)
    assert summary.miss_bearing_deg == pytest.approx(
        math.degrees(math.atan2(east, north)) % 360.0, abs=0.01
    )
    # the offline model (the guided solver, same inputs and profile) lands at the same point
    inputs = OpeningInputs(ground_altitude_m=GROUND_M)
    guided = GuidedInputs(
        track_heading_deg=SETTINGS['track_heading_deg'],
        wind_profile=WindProfile(*PROFILE.values()),
    )
    offline = solve_guided(inputs, guided, glide_duration_s=600.0)
    assert offline.landed
    east_m, north_m = offline.state(offline.end_s)[4:6]
    assert math.hypot(summary.east_m - east_m, summary.north_m - north_m) < 0.5  # the contract
    assert summary.time_s == pytest.approx(offline.end_s, abs=1e-3)


def by_stamp(messages):
    return {stamp_ns(m.header.stamp): m for m in messages}


def test_mag_is_the_local_field_in_the_banked_body_frame(flown):
    _, rec, received = flown
    expected = field_enu(-7.0, 58.0, 51.0) * 1e-6  # tesla
    mags = by_stamp(received['mag'])
    paired = 0
    for odom in rec.odometry:
        mag = mags.get(stamp_ns(odom.header.stamp))
        if mag is None:
            continue
        assert mag.header.frame_id == 'parafoil'
        b = mag.magnetic_field
        reading = np.array([b.x, b.y, b.z])
        assert np.linalg.norm(reading) == pytest.approx(51.0e-6, rel=1e-12)
        q = odom.pose.pose.orientation
        back = Rotation.from_quat([q.x, q.y, q.z, q.w]).apply(reading)
        np.testing.assert_allclose(back, expected, atol=1e-9 * 51.0e-6)
        assert list(mag.magnetic_field_covariance) == [0.0] * 9  # no noise: unknown
        paired += 1
    # every pair that arrived (a loaded machine may lose a message of either, keep last 10)
    assert paired > 0.9 * len(rec.odometry) > 300


def test_fix_velocity_is_the_time_derivative_of_the_fix(flown):
    _, rec, received = flown
    fixes = received['fix']
    velocities = by_stamp(received['fix_velocity'])
    times = np.array([stamp_ns(f.header.stamp) for f in fixes]) * 1e-9
    times -= times[0]
    enu = np.array(
        [enu_m(LAT0, LON0, GROUND_M, f.latitude, f.longitude, GROUND_M)[:2] for f in fixes]
    )
    up = np.array([f.altitude for f in fixes])
    t_f2 = OpeningInputs().t_f2_s
    errors = []
    for i in range(1, len(fixes) - 1):
        if times[i] < t_f2 + 2.0:  # the opening's jerk is no place for a 0.08 s difference
            continue
        # the three-point derivative on an uneven grid (late ticks make the two steps differ):
        # second order, as a central difference on an even one
        h1, h2 = times[i] - times[i - 1], times[i + 1] - times[i]
        weights = (-h2 / (h1 * (h1 + h2)), (h2 - h1) / (h1 * h2), h1 / (h2 * (h1 + h2)))
        position = np.column_stack([enu, up])[i - 1 : i + 2]
        rate = np.asarray(weights) @ position
        velocity = velocities[stamp_ns(fixes[i].header.stamp)]
        assert velocity.header.frame_id == 'map'
        v = velocity.twist.twist.linear
        errors.append(np.subtract((v.x, v.y, v.z), rate))
        assert velocity.twist.covariance[21] == -1.0
    errors = np.abs(errors)
    assert len(errors) > 200
    # a tenth of the GNSS velocity noise (0.1 m/s): the difference quotient's own error
    assert errors.max() < 0.01, errors.max(axis=0)
    speeds = [
        math.hypot(v.twist.twist.linear.x, v.twist.twist.linear.y) for v in velocities.values()
    ]
    assert min(speeds) > 5.0  # a moving load, not a vacuous comparison


def test_path_is_at_most_2_hz_and_ends_at_the_landing_point(flown):
    _, rec, received = flown
    paths = received['path']
    assert len(paths) >= 5
    stamps = np.array([stamp_ns(p.header.stamp) for p in paths])
    # a stamp is simulated time: wall time between two messages is its difference / RTF
    wall_gaps = np.diff(stamps) * 1e-9 / RTF
    assert np.all(wall_gaps[:-1] >= 0.5 - 1e-6), wall_gaps  # the last one: the end of the drop
    final = paths[-1]
    assert final.header.frame_id == 'map'
    assert all(p.header.frame_id == 'map' for p in final.poses)
    end = final.poses[-1].pose.position
    last = rec.odometry[-1].pose.pose.position
    assert (end.x, end.y, end.z) == (last.x, last.y, last.z)
    assert stamp_ns(final.poses[-1].header.stamp) == stamp_ns(rec.odometry[-1].header.stamp)
    # every pose is an odometry pose of the drop, 0.5 s of simulated time apart
    odometry = by_stamp(rec.odometry)
    pose_stamps = [stamp_ns(p.header.stamp) for p in final.poses]
    for pose in final.poses:
        position = odometry[stamp_ns(pose.header.stamp)].pose.pose.position
        assert (pose.pose.position.x, pose.pose.position.y) == (position.x, position.y)
    assert np.all(np.diff(pose_stamps)[:-1] >= 0.5e9)
    # each message extends the one before it
    for before, after in zip(paths[:-1], paths[1:], strict=True):
        assert len(after.poses) >= len(before.poses)


def test_a_bad_profile_on_the_command_line_is_refused_in_one_line(venv_bin, tmp_path):
    process = NodeProcess(
        venv_bin,
        tmp_path,
        '-r',
        '__ns:=/gnc_bad',
        '-p',
        'wind_profile_altitudes_m:=[0.0, 100.0]',
    )
    try:
        status = process.process.wait(timeout=120)
    finally:
        process.stop()
    assert status == 2
    lines = process.stderr().strip().splitlines()
    assert len(lines) == 1 and 'one length' in lines[0], lines


def test_the_defaults_are_the_field_at_the_default_deploy_point():
    settings = TelemetrySettings()
    # WMM2025 and IGRF-14 at 47.3977 N, 8.5456 E, 0.5 km, 2026.0: 3.55 / 3.54 deg,
    # 63.52 / 63.50 deg, 48.36 / 48.35 uT (docs/node.md)
    assert settings.magnetic_declination_deg == pytest.approx(3.54, abs=0.1)
    assert settings.magnetic_inclination_deg == pytest.approx(63.51, abs=0.1)
    assert settings.magnetic_field_ut == pytest.approx(48.36, abs=0.1)
