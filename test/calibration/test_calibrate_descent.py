"""calibrate_descent: the descent fit against drops the installed node flew and recorded.

One installed ``opening_node`` flies two noisy drops (GNSS noise on, a wind of 2.5 m/s east
and -1 m/s north) under straight legs, turns both ways and symmetric brake, commanded by the
test on ``brake_command`` at the schedule's simulated times (:mod:`descent_flights`), each
recorded by the installed ``recorder``: the point mass with max_bank_deg 28,
bank_time_constant_s 0.7, brake_drag_gain 1.6, and the rigid body with Cnda 0.02, CL0 0.28.
Each recording is fitted once per module and read by every test: the values flown are the
independent truth. The point mass's written params file then starts a second node
(``--params-file``), which flies the same schedule: it must land where the true canopy does
with the brakes it flew. The same flight written as a PX4 ULog by a writer of the format's
own (:mod:`ulog_writer`) must give the same estimates.

The node runs at real_time_factor 20 and update_rate_hz 200: a tick every 0.1 s of simulated
time (10 Hz of GNSS, two samples a fit bin of 0.2 s), a 150 s glide in 7.5 s of wall time.
The node keeps 200 Hz and the recorder records every tick here; a late tick only spaces the
samples wider, and the fit takes each brake change from the tick before the one that shows
it (the node's rule, :func:`parafoil_sim.calibration.flight_log.acting_brakes`), so no rate
biases it. 500 Hz at factor 50 ran at 85 Hz on this loaded machine (ticks 0.6 s apart).
"""

import contextlib
import io
import json
import math
import os
from pathlib import Path
import signal
import subprocess

from descent_flights import Flown, Pilot
from node_helpers import NodeProcess
import numpy as np
import pytest
from suite_groups import ROS_GRAPH
import yaml

from parafoil_sim.calibration.calibrate_descent import main
from parafoil_sim.calibration.descent_fit import DEFAULT_FIT, FLIGHT_PLAN, POINT_MASS
from parafoil_sim.calibration.log_readers import read_mcap
from parafoil_sim.model.guided_stepper import fly
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.parameters import NUMERIC_BY_NAME
from parafoil_sim.sensors.settings import TelemetrySettings

#: Two node starts, two recorder starts and three drops; the fits are module fixtures.
pytestmark = ROS_GRAPH

NS = '/descent'
FITTED_NS = '/fitted'
FLOWN = {'max_bank_deg': 28.0, 'bank_time_constant_s': 0.7, 'brake_drag_gain': 1.6}
RIGID_FLOWN = {'Cnda': 0.02, 'CL0': 0.28}
HELD = {'deploy_altitude_m': 1500.0}
WIND = (2.5, -1.0)
#: Straight legs, a right and a left turn, symmetric brake, full right, full symmetric.
SCHEDULE = list(FLIGHT_PLAN)
GLIDE_S = 150.0
#: Simulated seconds per wall second, and ticks per wall second: a tick each 0.1 s simulated.
RATE = {'real_time_factor': 20.0, 'update_rate_hz': 200.0}
#: The params file's drop, compared at its end only: at the largest factor (1.5 s of wall
#: time; the state at a tick is the model's whatever the ticks' spacing, docs/node.md).
FASTEST = {'real_time_factor': 100.0, 'update_rate_hz': 200.0}
NOISE = {'sensor_noise': True, 'noise_seed': 3}
#: The GNSS velocity noise per axis and sample (the node's default), m/s.
VELOCITY_NOISE_MPS = 0.1


def _settings(flown: dict) -> DropSettings:
    telemetry = TelemetrySettings(wind_east_mps=WIND[0], wind_north_mps=WIND[1])
    return DropSettings(inputs=OpeningInputs(**HELD, **flown), telemetry=telemetry)


def _values(flown: dict, **node: object) -> dict:
    """The node's parameters of a drop: ``flown``, the other drop's inputs at their defaults."""
    defaults = OpeningInputs().as_dict()
    values = {name: defaults[name] for name in (*FLOWN, *RIGID_FLOWN)}
    wind = {'wind_east_mps': WIND[0], 'wind_north_mps': WIND[1]}
    return {**values, **HELD, **flown, **wind, **NOISE, **RATE, **node}


@pytest.fixture(scope='module')
def flights(venv_bin, tmp_path_factory) -> dict[str, Flown]:
    """The point-mass and the rigid-body drop, flown by one node, each recorded."""
    directory = tmp_path_factory.mktemp('descent')
    node = NodeProcess(venv_bin, directory, '-r', f'__ns:={NS}')
    try:
        node.wait_ready()
        pilot = Pilot(NS, 'descent_test')
        try:
            return {
                'point_mass': pilot.fly(
                    SCHEDULE,
                    _settings(FLOWN).inputs,
                    GLIDE_S,
                    record_to=(venv_bin, directory / 'point_mass'),
                    **_values(FLOWN, descent_model='point_mass'),
                ),
                'rigid_body': pilot.fly(
                    SCHEDULE,
                    _settings(RIGID_FLOWN).inputs,
                    GLIDE_S,
                    record_to=(venv_bin, directory / 'rigid_body'),
                    **_values(RIGID_FLOWN, descent_model='rigid_body'),
                ),
            }
        finally:
            pilot.close()
    finally:
        assert node.stop(signal.SIGINT) == 0, node.output()


@pytest.fixture(scope='module')
def rigid_fitting(venv_bin, flights, tmp_path_factory):
    """The installed ``calibrate_descent`` fitting the rigid-body drop, started, not awaited.

    The fit is half a minute of computation: started with the module's first test (``drop``
    asks for it), it runs while the point-mass tests do, and :func:`rigid_fit`, for the last
    test, waits for it. Its output goes to files (a pipe nobody reads would fill).
    """
    out = tmp_path_factory.mktemp('rigid_fit')
    path = flights['rigid_body'].recording
    command = [os.path.join(venv_bin, 'calibrate_descent'), '--recording', str(path)]
    command += ['--model', 'rigid_body', '--json', '--deploy-altitude-m', '1500']
    with open(out / 'fit.json', 'w') as stdout, open(out / 'fit.err', 'w') as stderr:
        process = subprocess.Popen(command, stdout=stdout, stderr=stderr)
    try:
        yield process, out, path
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=10.0)


@pytest.fixture(scope='module')
def drop(flights, rigid_fitting):
    flown = flights['point_mass']
    return flown.recording, flown


def _glide_start_candidates(path: Path) -> np.ndarray:
    """The first two fixes at or after full opening (t_f2), in the log's seconds.

    The phase ``gliding`` goes with the tick that passes t_f2, after its fix; the reader puts
    it on the first fix received at or after it: that tick's or the next.
    """
    fixes = read_mcap(path).fix_time_s
    return fixes[fixes >= _settings(FLOWN).inputs.t_f2_s][:2]


def _samples_per_bin(path: Path) -> int:
    """The fixes each 0.2 s bin of the fit averages (as flight_log counts them)."""
    return max(1, round(0.2 / float(np.median(np.diff(read_mcap(path).velocity_time_s)))))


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


def test_the_fit_recovers_the_flown_values(drop, fitted):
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
    # the residuals are the noise: GNSS velocity 0.1 m/s per axis, averaged over a bin
    noise = VELOCITY_NOISE_MPS / math.sqrt(_samples_per_bin(drop[0]))
    assert result['residuals']['velocity_rms_mps'] == pytest.approx(noise, rel=0.15)
    # the window starts at full open (t_f2 1.49 s): the tick that passes it, or the next
    assert np.any(np.abs(_glide_start_candidates(drop[0]) - result['window']['from_s']) < 1e-9)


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


@pytest.fixture(scope='module')
def fitted_node(venv_bin, fitted, tmp_path_factory):
    """The installed node started on the written params file; the drop it flies.

    The same schedule, commanded the same way; the brakes act at the ticks of this drop,
    tenths of a second from those of the recorded one (80 m apart at the end on one run):
    so the drop is compared with the true canopy flown with its own brakes as they acted.
    """
    params = fitted[1]
    written = yaml.safe_load(params.read_text())['/**/parafoil_opening']['ros__parameters']
    node = NodeProcess(
        venv_bin,
        tmp_path_factory.mktemp('fitted'),
        '-r',
        f'__ns:={FITTED_NS}',
        '--params-file',
        str(params),
    )
    try:
        node.wait_ready()
        pilot = Pilot(FITTED_NS, 'fitted_test')
        try:
            read_back = pilot.graph.get_parameters(f'{FITTED_NS}/parafoil_opening', *written)
            settings = DropSettings.from_values(written)
            flown = pilot.fly(SCHEDULE, settings.inputs, GLIDE_S, **FASTEST)
        finally:
            pilot.close()
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.output()
    return written, read_back, flown


def test_the_node_takes_the_written_params_file(fitted_node):
    written, read_back, _ = fitted_node
    assert {'lift_area_full_ratio', 'drag_area_full_ratio', 'wind_east_mps'} <= set(written)
    assert read_back == written


def _end_of(flown: dict, brakes) -> tuple[float, float, float]:
    """Where the true canopy and wind, flown offline with ``brakes``, end the drop."""
    truth = _settings(flown)
    end = fly(truth.inputs, truth.guided, brakes, glide_duration_s=GLIDE_S)[-1]
    return end.east_m, end.north_m, end.altitude_m


def test_the_recorded_drop_is_the_true_canopy_flown_with_its_brakes(drop):
    """The node's recorded drop ends where the model of the values flown does (docs/node.md:
    the published state is the offline model's to 2e-8 relative), with the brakes as they
    acted: so the true canopy with another drop's brakes is what that drop is compared with."""
    flown = drop[1]
    assert flown.end_time_s == pytest.approx(_settings(FLOWN).inputs.t_f2_s + GLIDE_S, abs=1e-6)
    expected = _end_of(FLOWN, flown.brakes)
    assert flown.end_enu_m == pytest.approx(expected, abs=0.01)


def test_the_params_file_flies_the_fitted_canopy_where_the_flown_one_lands(fitted_node):
    """The node on the params file, with the same brakes (as they acted in its drop) and the
    same wind, ends within metres of where the true canopy does."""
    _, _, flown = fitted_node
    east, north, altitude = _end_of(FLOWN, flown.brakes)
    miss = math.hypot(flown.end_enu_m[0] - east, flown.end_enu_m[1] - north)
    assert miss < 5.0, miss
    assert abs(flown.end_enu_m[2] - altitude) < 5.0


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
    assert f'{NS}/fix' in topics and f'{NS}/brake_state' in topics
    # the recording holds the drop from its first tick (t = 0: the deploy point), so the
    # log's seconds (since the first fix) are the drop's simulated seconds
    odometry = next(m for m in _decoded(drop[0]) if m[0] == 'odometry')[1]
    position = odometry.pose.pose.position
    assert (position.x, position.y, position.z) == (0.0, 0.0, HELD['deploy_altitude_m'])


def _decoded(mcap_path: Path):
    """``(last segment of the topic, message, header stamp ns)`` of a recording, in order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from node_helpers import stamp_ns

    with mcap_path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, ros in reader.iter_decoded_messages():
            stamp = stamp_ns(ros.header.stamp) if hasattr(ros, 'header') else None
            yield channel.topic.rsplit('/', 1)[-1], ros, stamp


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
    """The recording's fix, velocity, attitude and brakes as PX4 topics (times in us).

    Times are the messages' stamps (the node's simulated clock), from a boot 1 s before the
    first. A PX4 servo output holds from its timestamp; a brake_state shows the brakes that
    acted since the tick before: so each one's values are written at the stamp before it.
    """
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
    boot_ns, brake_us = None, None
    for name, ros, stamp in _decoded(mcap_path):
        if stamp is None:
            continue
        if boot_ns is None:
            boot_ns = stamp - 1_000_000_000
        us = (stamp - boot_ns) // 1000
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
            if brake_us is not None:
                servos.add(brake_us, 2.0 * left - 1.0, 2.0 * right - 1.0, *([0.0] * 6))
            brake_us = us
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
    """The recording under other names: TwistStamped velocity, Float64MultiArray brakes.

    Logged at their stamps, as a system that runs in real time logs them (the header-less
    brakes are read at their log time).
    """
    from geometry_msgs.msg import TwistStamped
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
    for name, ros, stamp in _decoded(mcap_path):
        if name == 'fix':
            out = NavSatFix(latitude=ros.latitude, longitude=ros.longitude, altitude=ros.altitude)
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
        rec.write(ids[name], stamp, stamp, serialize_message(out))
    rec.close()


def test_a_foreign_bag_with_standard_messages_reads_as_the_same_flight(drop, tmp_path):
    """Other topic names and types, no phase: the same log, so the same estimates."""
    from parafoil_sim.calibration.log_readers import TopicNames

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
    assert np.any(np.abs(_glide_start_candidates(drop[0]) - own.glide_start_s) < 1e-9)
    assert foreign.glide_start_s is None and foreign.end_s is None  # no phase: the whole log


def test_a_bag_folder_without_mcap_files_is_refused(capsys, tmp_path):
    folder = tmp_path / 'bag'
    folder.mkdir()
    (folder / 'flight_0.db3').write_bytes(b'SQLite format 3\x00')
    status, _, err = _run(capsys, '--recording', folder)
    assert status == 2 and 'sqlite3 storage; convert it to MCAP first' in err


# --- The rigid body ---------------------------------------------------------------------


@pytest.fixture(scope='module')
def rigid_fit(rigid_fitting):
    """The node's rigid-body drop (Cnda 0.02, CL0 0.28), fitted once; and its recording."""
    process, out, path = rigid_fitting
    status = process.wait(timeout=600.0)
    err = (out / 'fit.err').read_text()
    assert status == 0, err
    return json.loads((out / 'fit.json').read_text()), err, path


def test_the_rigid_body_fit_recovers_the_flown_coefficients(rigid_fit):
    result, err, path = rigid_fit
    flown = {**OpeningInputs().as_dict(), **RIGID_FLOWN}
    assert set(result['estimates']) == {'CL0', 'CD0', 'CLds', 'CDds', 'Cnda', 'Cnr'}
    for name, estimate in result['estimates'].items():
        value, error = estimate['value'], estimate['std_error']
        assert value == pytest.approx(flown[name], rel=0.10), name
        assert abs(value - flown[name]) <= 3.0 * error, (name, value, error)
    wind = result['wind']
    for key, truth in zip(('east_mps', 'north_mps'), WIND, strict=True):
        assert abs(wind[key] - truth) <= 0.3
        assert abs(wind[key] - truth) <= 3.0 * wind[key.replace('_mps', '_std_error_mps')]
    # the steady turn rate is set by Cnda / Cnr: the fit says how little tells them apart
    assert 'Cnda and Cnr are correlated' in err
    noise = VELOCITY_NOISE_MPS / math.sqrt(_samples_per_bin(path))
    assert result['residuals']['velocity_rms_mps'] == pytest.approx(noise, rel=0.15)
