"""calibrate_descent: the descent fit against drops flown with known, non-default values.

One noisy drop (max_bank_deg 28, bank_time_constant_s 0.7, brake_drag_gain 1.6, wind 2.5 m/s
east and -1 m/s north, GNSS noise on) under straight legs, turns both ways and symmetric
brake, recorded offline as the node's topics through the recorder's writer
(:mod:`descent_recording`; no ROS graph), is fitted once per module and read by every test:
the values flown are the independent truth. The same flight written as a PX4 ULog by a
writer of the format's own (:mod:`ulog_writer`) must give the same estimates.
"""

import contextlib
import io
import json
import math
from pathlib import Path

from descent_recording import NAMESPACE, record_drop
import numpy as np
import pytest
from suite_groups import shared_fixtures
import yaml

from parafoil_sim.calibration.calibrate_descent import main
from parafoil_sim.calibration.descent_fit import DEFAULT_FIT, FLIGHT_PLAN, POINT_MASS
from parafoil_sim.model.guided import BrakeSchedule
from parafoil_sim.model.guided_stepper import fly
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.parameters import NUMERIC_BY_NAME
from parafoil_sim.sensors.settings import TelemetrySettings

#: The recording and the fits are module fixtures of tens of seconds: computed once.
pytestmark = shared_fixtures(__name__)

FLOWN = {'max_bank_deg': 28.0, 'bank_time_constant_s': 0.7, 'brake_drag_gain': 1.6}
HELD = {'deploy_altitude_m': 1500.0}
WIND = (2.5, -1.0)
#: Straight legs, a right and a left turn, symmetric brake, full right, full symmetric.
SCHEDULE = list(FLIGHT_PLAN)
GLIDE_S = 150.0
RATE_HZ = 5.0


def _settings(seed: int = 3) -> DropSettings:
    telemetry = TelemetrySettings(
        wind_east_mps=WIND[0], wind_north_mps=WIND[1], sensor_noise=True, noise_seed=seed
    )
    return DropSettings(inputs=OpeningInputs(**HELD, **FLOWN), telemetry=telemetry)


@pytest.fixture(scope='module')
def drop(tmp_path_factory):
    path = tmp_path_factory.mktemp('descent') / 'drop.mcap'
    truth = record_drop(path, _settings(), SCHEDULE, GLIDE_S, RATE_HZ)
    return path, truth


def _run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def _fit_once(*argv) -> tuple[dict, str]:
    """Run the tool in process (a module fixture has no capsys): its JSON and its stderr."""
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main([str(a) for a in argv])
    assert status == 0, stderr.getvalue()
    return json.loads(stdout.getvalue()), stderr.getvalue()


@pytest.fixture(scope='module')
def fitted(drop, tmp_path_factory):
    path, _ = drop
    out = tmp_path_factory.mktemp('fit')
    params, plot = out / 'fitted.yaml', out / 'fit.png'
    result, err = _fit_once(
        '--recording',
        path,
        '--json',
        '--params-out',
        params,
        '--plot',
        plot,
        '--deploy-altitude-m',
        '1500',
    )
    return result, params, plot, err


def test_the_fit_recovers_the_flown_values(fitted):
    result = fitted[0]
    flown = {**OpeningInputs().as_dict(), **FLOWN}
    assert set(result['estimates']) == set(DEFAULT_FIT[POINT_MASS])
    for name, estimate in result['estimates'].items():
        value, error = estimate['value'], estimate['std_error']
        assert value == pytest.approx(flown[name], rel=0.10), name
        assert abs(value - flown[name]) <= 3.0 * error, (name, value, error)
    wind = result['wind']
    for key, truth in zip(('east_mps', 'north_mps'), WIND, strict=True):
        assert abs(wind[key] - truth) <= 0.3
        assert abs(wind[key] - truth) <= 3.0 * wind[key.replace('_mps', '_std_error_mps')]
    assert result['not_estimable'] == {} and result['warnings'] == []
    # the residuals are the noise: GNSS velocity 0.1 m/s per axis, one sample per bin
    assert result['residuals']['velocity_rms_mps'] == pytest.approx(0.1, rel=0.15)
    assert result['window']['from_s'] == pytest.approx(1.6, abs=0.2)  # full open, t_f2 1.49 s


def test_the_correlation_matrix_is_one_on_its_diagonal(fitted):
    matrix = np.array(fitted[0]['correlation']['matrix'])
    assert matrix.shape == (14, 14)  # 6 inputs, the wind, the initial state
    assert np.allclose(np.diag(matrix), 1.0)
    assert np.allclose(matrix, matrix.T)
    assert np.all(np.abs(matrix) <= 1.0 + 1e-9)


def test_the_params_file_is_a_node_parameters_file(fitted):
    result, params, plot, _ = fitted
    assert plot.stat().st_size > 10_000
    document = yaml.safe_load(params.read_text())
    parameters = document['/**/parafoil_opening']['ros__parameters']
    assert set(parameters) <= set(NUMERIC_BY_NAME)
    for name, estimate in result['estimates'].items():
        assert parameters[name] == estimate['value']
    assert parameters['deploy_altitude_m'] == 1500.0
    assert parameters['wind_east_mps'] == result['wind']['east_mps']
    DropSettings.from_values(parameters)  # the node's own check of every value


def test_the_fitted_canopy_lands_where_the_flown_one_does(fitted):
    """The params file's canopy and wind, flown with the same brakes, lands within metres."""
    params = yaml.safe_load(fitted[1].read_text())['/**/parafoil_opening']['ros__parameters']
    settings = DropSettings.from_values(params)
    brakes = BrakeSchedule(*zip(*SCHEDULE, strict=True))
    truth = _settings()
    flown = fly(truth.inputs, truth.guided, brakes, glide_duration_s=GLIDE_S)[-1]
    again = fly(settings.inputs, settings.guided, brakes, glide_duration_s=GLIDE_S)[-1]
    miss = math.hypot(flown.east_m - again.east_m, flown.north_m - again.north_m)
    assert miss < 5.0, miss
    assert abs(flown.altitude_m - again.altitude_m) < 5.0


def test_a_window_without_turn_or_symmetric_brake_warns_and_reports_neither(drop, capsys):
    path, _ = drop
    status, out, err = _run(
        capsys, '--recording', path, '--json', '--to-s', '14.9', '--deploy-altitude-m', '1500'
    )
    assert status == 0, err
    result = json.loads(out)
    left_out = {'max_bank_deg', 'bank_time_constant_s', 'brake_drag_gain', 'brake_lift_gain'}
    assert set(result['not_estimable']) == left_out
    assert set(result['estimates']) == {'lift_area_full_ratio', 'drag_area_full_ratio'}
    assert 'max_bank_deg, bank_time_constant_s not estimable: no turn' in err
    assert 'brake_drag_gain, brake_lift_gain not estimable: no symmetric brake' in err


@pytest.mark.parametrize(
    'extra,message',
    [
        (['--fix-topic', 'gps'], "no fix topic 'gps' in the recording"),
        (['--from-s', '400'], 'holds no glide'),
        (['--from-s', '10', '--to-s', '10.5', '--wind-bands', '5'], 'too few points for the'),
        (['--fit', 'max_bank_deg,nonsense'], "unknown model input 'nonsense'"),
        (['--wind-bands', '0'], '--wind-bands 0 must be >= 1'),
    ],
)
def test_bad_input_is_one_line_and_exit_2(drop, capsys, tmp_path, extra, message):
    path, _ = drop
    params = tmp_path / 'p.yaml'
    status, out, err = _run(capsys, '--recording', path, '--params-out', params, *extra)
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not params.exists() and out == ''


def test_a_file_that_is_not_a_recording_is_refused(capsys, tmp_path):
    junk = tmp_path / 'notes.mcap'
    junk.write_text('not a recording\n')
    status, _, err = _run(capsys, '--recording', junk)
    assert status == 2 and 'is not a readable MCAP recording' in err
    assert len(err.strip().splitlines()) == 1


def test_an_existing_output_is_not_overwritten(drop, capsys, tmp_path):
    path, _ = drop
    params = tmp_path / 'p.yaml'
    params.write_text('mine\n')
    status, _, err = _run(capsys, '--recording', path, '--params-out', params)
    assert status == 2 and 'exists; nothing was overwritten' in err
    assert params.read_text() == 'mine\n'


def test_the_topics_are_the_namespaced_recording_s(drop):
    from mcap.reader import make_reader

    with Path(drop[0]).open('rb') as stream:
        topics = {c.topic for c in make_reader(stream).get_summary().channels.values()}
    assert f'{NAMESPACE}/fix' in topics and f'{NAMESPACE}/brake_state' in topics


# --- The same flight as a PX4 ULog ------------------------------------------------------


def _quaternion_product(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


#: ENU to NED (x and y swapped, z flipped) and FLU to FRD: rotations by pi, (w, x, y, z).
NED_FROM_ENU = (0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0)
FLU_FROM_FRD = (0.0, 1.0, 0.0, 0.0)


def write_drop_as_ulog(mcap_path: Path, ulog_path: Path) -> None:
    """The recording's fix, velocity, attitude and brakes as PX4 topics (times in us)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from ulog_writer import Topic, write_ulog

    gps = Topic(
        'vehicle_gps_position',
        [
            ('uint64_t', 'timestamp'),
            ('double', 'latitude_deg'),
            ('double', 'longitude_deg'),
            ('double', 'altitude_msl_m'),
        ],
    )
    local = Topic(
        'vehicle_local_position',
        [('uint64_t', 'timestamp'), ('float', 'vx'), ('float', 'vy'), ('float', 'vz')],
    )
    attitude = Topic('vehicle_attitude', [('uint64_t', 'timestamp'), ('float[4]', 'q')])
    servos = Topic('actuator_servos', [('uint64_t', 'timestamp'), ('float[8]', 'control')])
    with mcap_path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, ros in reader.iter_decoded_messages():
            us = message.log_time // 1000 - 1_699_999_000_000_000  # since the logger's boot
            name = channel.topic.rsplit('/', 1)[-1]
            if name == 'fix':
                gps.add(us, ros.latitude, ros.longitude, ros.altitude)
            elif name == 'fix_velocity':
                v = ros.twist.twist.linear
                local.add(us, v.y, v.x, -v.z)
            elif name == 'imu':
                o = ros.orientation
                q = _quaternion_product(
                    _quaternion_product(NED_FROM_ENU, (o.w, o.x, o.y, o.z)), FLU_FROM_FRD
                )
                attitude.add(us, *q)
            elif name == 'brake_state':
                left, right = ros.position
                servos.add(us, 2.0 * left - 1.0, 2.0 * right - 1.0, *([0.0] * 6))
    write_ulog(ulog_path, [gps, local, attitude, servos])


def test_the_same_flight_as_a_ulog_gives_the_same_estimates(drop, fitted, capsys, tmp_path):
    result = fitted[0]
    ulog = tmp_path / 'drop.ulg'
    write_drop_as_ulog(drop[0], ulog)
    window = result['window']
    status, out, err = _run(
        capsys,
        '--ulog',
        ulog,
        '--json',
        '--from-s',
        window['from_s'] - 0.01,
        '--to-s',
        window['to_s'] + 0.01,
        '--deploy-altitude-m',
        '1500',
    )
    assert status == 0, err
    again = json.loads(out)
    assert again['window']['duration_s'] == pytest.approx(window['duration_s'], abs=0.03)
    for name, estimate in result['estimates'].items():
        other = again['estimates'][name]
        assert abs(other['value'] - estimate['value']) <= 0.01 * estimate['std_error'], name
        assert other['std_error'] == pytest.approx(estimate['std_error'], rel=1e-3)
    for key in ('east_mps', 'north_mps'):
        assert again['wind'][key] == pytest.approx(result['wind'][key], abs=1e-4)


def test_a_file_that_is_not_a_ulog_is_refused(capsys, tmp_path):
    junk = tmp_path / 'flight.ulg'
    junk.write_bytes(b'\x00' * 64)
    status, _, err = _run(capsys, '--ulog', junk)
    assert status == 2 and 'is not a readable ULog' in err
    assert len(err.strip().splitlines()) == 1


def test_a_ulog_brake_field_that_is_not_an_actuator_is_refused(capsys, tmp_path):
    status, _, err = _run(capsys, '--ulog', tmp_path / 'x.ulg', '--ulog-left', 'battery.v')
    assert status == 2 and "--ulog-left 'battery.v': not a field of actuator_outputs" in err


# --- The same flight as another system's rosbag2 folder ---------------------------------


def write_drop_as_foreign_bag(mcap_path: Path, folder: Path) -> None:
    """The recording under other names: TwistStamped velocity, Float64MultiArray brakes."""
    from geometry_msgs.msg import TwistStamped
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message
    from recording_helpers import add_typed_channel
    from sensor_msgs.msg import Imu, NavSatFix
    from std_msgs.msg import Float64MultiArray

    from parafoil_sim.recorder.mcap_file import McapRecording

    folder.mkdir()
    (folder / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 9}\n')
    rec = McapRecording(
        str(folder / 'flight_0.mcap'), compression='none', chunk_size=1 << 20, fsync=False
    )
    kinds = {
        'fix': ('/gps/fix', 'sensor_msgs/msg/NavSatFix'),
        'fix_velocity': ('/gps/vel', 'geometry_msgs/msg/TwistStamped'),
        'imu': ('/imu/data', 'sensor_msgs/msg/Imu'),
        'brake_state': ('/servo/brakes', 'std_msgs/msg/Float64MultiArray'),
    }
    ids = {k: add_typed_channel(rec, topic, kind) for k, (topic, kind) in kinds.items()}
    with mcap_path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, ros in reader.iter_decoded_messages():
            name = channel.topic.rsplit('/', 1)[-1]
            if name == 'fix':
                out = NavSatFix(
                    latitude=ros.latitude, longitude=ros.longitude, altitude=ros.altitude
                )
            elif name == 'fix_velocity':
                out = TwistStamped()
                out.twist.linear = ros.twist.twist.linear
            elif name == 'imu':
                out = Imu(orientation=ros.orientation, angular_velocity=ros.angular_velocity)
            elif name == 'brake_state':
                out = Float64MultiArray(data=list(ros.position))
            else:
                continue
            if hasattr(out, 'header'):
                out.header.stamp = ros.header.stamp
            rec.write(ids[name], message.log_time, message.log_time, serialize_message(out))
    rec.close()


def test_a_foreign_bag_with_standard_messages_reads_as_the_same_flight(drop, tmp_path):
    """Other topic names and types, no phase: the same log, so the same estimates."""
    from parafoil_sim.calibration.log_readers import read_mcap, TopicNames

    folder = tmp_path / 'bag'
    write_drop_as_foreign_bag(drop[0], folder)
    names = TopicNames(fix='gps/fix', velocity='/gps/vel', imu='imu/data', brakes='brakes')
    foreign, own = read_mcap(folder, names), read_mcap(drop[0])
    for field in (
        'fix_time_s',
        'position_enu_m',
        'velocity_time_s',
        'velocity_enu_mps',
        'brake_time_s',
        'brakes',
        'attitude_time_s',
        'attitude_rad',
        'rates_frd_radps',
    ):
        assert np.array_equal(getattr(foreign, field), getattr(own, field)), field
    assert own.glide_start_s == pytest.approx(1.6, abs=0.2)
    assert foreign.glide_start_s is None and foreign.end_s is None  # no phase: the whole log


def test_a_bag_folder_without_mcap_files_is_refused(capsys, tmp_path):
    folder = tmp_path / 'bag'
    folder.mkdir()
    (folder / 'flight_0.db3').write_bytes(b'SQLite format 3\x00')
    status, _, err = _run(capsys, '--recording', folder)
    assert status == 2 and 'sqlite3 storage; convert it to MCAP first' in err


# --- The rigid body ---------------------------------------------------------------------

RIGID_FLOWN = {'Cnda': 0.02, 'CL0': 0.28}


@pytest.fixture(scope='module')
def rigid_fit(tmp_path_factory):
    """A rigid-body drop (Cnda 0.02, CL0 0.28) flown offline, recorded and fitted once."""
    path = tmp_path_factory.mktemp('rigid') / 'rigid.mcap'
    telemetry = TelemetrySettings(
        wind_east_mps=WIND[0], wind_north_mps=WIND[1], sensor_noise=True, noise_seed=3
    )
    settings = DropSettings(inputs=OpeningInputs(**HELD, **RIGID_FLOWN), telemetry=telemetry)
    record_drop(path, settings, SCHEDULE, GLIDE_S, RATE_HZ, descent_model='rigid_body')
    return _fit_once(
        '--recording', path, '--model', 'rigid_body', '--json', '--deploy-altitude-m', '1500'
    )


def test_the_rigid_body_fit_recovers_the_flown_coefficients(rigid_fit):
    result, err = rigid_fit
    flown = {**OpeningInputs().as_dict(), **RIGID_FLOWN}
    assert set(result['estimates']) == {'CL0', 'CD0', 'CLds', 'CDds', 'Cnda', 'Cnr'}
    for name, estimate in result['estimates'].items():
        value, error = estimate['value'], estimate['std_error']
        assert value == pytest.approx(flown[name], rel=0.10), name
        assert abs(value - flown[name]) <= 3.0 * error, (name, value, error)
    for key, truth in zip(('east_mps', 'north_mps'), WIND, strict=True):
        assert abs(result['wind'][key] - truth) <= 0.3
    # the steady turn rate is set by Cnda / Cnr: the fit says how little tells them apart
    assert 'Cnda and Cnr are correlated' in err
    assert result['residuals']['velocity_rms_mps'] == pytest.approx(0.1, rel=0.15)
