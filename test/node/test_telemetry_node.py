"""Out of process: the installed opening_node and recorder, two drops, read back from the MCAP.

Short warm-up drops first (10x real time, no glide), not checked: a recorder that has just
subscribed can miss the first messages while the node's writers match it (its ``ready`` is
the recorder's side of the match; the node's side can come seconds later when a discovery
message is lost and resent), so warm-ups are flown until the file, read while it is written,
holds one from its first tick on every tick topic. Drop A: 200 Hz, 2x
real time, a track of 30 degrees and a wind, no noise. Drop B: 1 kHz, real time, sensor noise
on. The recorder records its defaults (the whole topic contract); the checks read the file with
mcap + mcap_ros2 (embedded schemas only) and with rosbags. The i-th opening_force message (no
header) belongs to the i-th odometry: one tick publishes them in order on one reliable
connection each, and the file holds every message (counts checked).
"""

from collections import defaultdict
import dataclasses
import functools
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Callable

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from node_helpers import Graph, NodeProcess, PHASE_QOS, stamp_ns
import numpy as np
from paths import REPO
import pytest
from rclpy.serialization import deserialize_message
from recording_helpers import on_disk
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import NavSatFix
from sensor_oracles import CLAIMED_FIX_ERROR_M, drag_lift_over_mass, enu_m
from std_msgs.msg import String
from suite_groups import ROS_GRAPH

from parafoil_sim import topics
from parafoil_sim.model.atmosphere import G0_MPS2, pressure_pa
from parafoil_sim.model.dynamics import DropConstants
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.stepper import DropSample
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

pytestmark = ROS_GRAPH

NS = '/telemetry'
NODE = f'{NS}/parafoil_opening'
INPUTS = OpeningInputs()
WARM_UP = {'real_time_factor': 10.0, 'glide_duration_s': 0.1}
DROP_A = {
    'glide_duration_s': 10.0,
    'update_rate_hz': 200.0,
    'real_time_factor': 2.0,
    'track_heading_deg': 30.0,
    'wind_east_mps': 6.0,
    'wind_north_mps': -4.0,
    'deploy_latitude_deg': 35.0,
    'deploy_longitude_deg': -117.0,
}
DROP_B = {
    'update_rate_hz': 1000.0,
    'real_time_factor': 1.0,
    'glide_duration_s': 2.0,
    'track_heading_deg': 0.0,
    'wind_east_mps': 0.0,
    'wind_north_mps': 0.0,
    'sensor_noise': True,
    'noise_seed': 11,
}


def relative(topic: topics.Topic) -> str:
    return topic.name if topic.name.startswith('/') else f'{NS}/{topic.name}'


#: The message class of each recorded topic, by its name in the file.
MESSAGE_CLASSES = {relative(t): t.message_class() for t in topics.recorded()}


@functools.cache
def drop_constants() -> DropConstants:
    """The constants of every drop here (computed once, at first use)."""
    return DropConstants.from_inputs(INPUTS)


@functools.cache
def zero_state() -> DropSample:
    """The state at t = 0 of every drop here (computed at first use, not at collection)."""
    return GuidedStepper(INPUTS).sample()


#: Where a drop starts on the topics it is split by: the message holding the state at t = 0
#: (the same inputs give the same first values). The three without a header, then odometry.
AT_ZERO = {
    topics.VELOCITY: lambda m: m.data == zero_state().velocity_mps,
    topics.TRAJECTORY_ANGLE: lambda m: m.data == zero_state().path_angle_rad,
    topics.OPENING_FORCE: lambda m: m.data == zero_state().opening_force_n,
    topics.ODOMETRY: lambda m: (
        (m.pose.pose.position.x, m.pose.pose.position.z) == (0.0, zero_state().altitude_m)
    ),
}
#: The tick topics without a header: a drop's start is the message holding the t = 0 state.
ZERO_STATE = (topics.VELOCITY, topics.TRAJECTORY_ANGLE, topics.OPENING_FORCE)


class Drops:
    """The decoded recording, message lists by topic in file order, split by drop."""

    def __init__(self, path: Path, drops_flown: int) -> None:
        self.path = path
        self.drops_flown = drops_flown  # the warm-ups and drops A and B, counted by the test
        self.schemas: dict[str, str] = {}
        self.by_topic: dict[str, list] = defaultdict(list)
        with open(path, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for schema, channel, _, msg in reader.iter_decoded_messages(log_time_order=False):
                self.schemas[channel.topic] = schema.name
                self.by_topic[channel.topic].append(msg)

    def topic(self, topic: topics.Topic) -> list:
        return self.by_topic[relative(topic)]

    def drop(self, index: int) -> dict[str, list]:
        """The tick topics of drop ``index`` (0 A, 1 B), each topic split on its own.

        A drop starts where a message holds the exact state at t = 0 (the same inputs give
        the same first values), so messages lost in the warm-up cannot shift the windows;
        stamped topics are split at the stamps of the odometry's starts. (Drop B's stamps
        follow drop A's directly: at 2x real time drop A's stamps ran ahead of the wall clock,
        and stamps never run backwards.)
        """
        result, epochs = {}, []
        for topic, starts_here in AT_ZERO.items():
            messages = self.topic(topic)
            starts = [i for i, m in enumerate(messages) if starts_here(m)][-2:]
            assert len(starts) == 2, f'{topic.name}: expected two drops after the warm-up'
            window = slice(starts[index], starts[1] if index == 0 else None)
            result[topic.name] = messages[window]
            if topic is topics.ODOMETRY:
                epochs = [stamp_ns(messages[i].header.stamp) for i in starts]
        low, high = epochs[index], (epochs[1] if index == 0 else None)
        for topic in topics.TICK_TOPICS:
            if topic.name not in result:
                result[topic.name] = [
                    m
                    for m in self.topic(topic)
                    if low <= stamp_ns(m.header.stamp)
                    and (high is None or stamp_ns(m.header.stamp) < high)
                ]
        return result


def flushed_messages(path: Path) -> dict[str, list]:
    """The messages of ``path`` by topic, read while the recorder writes it (:func:`on_disk`)."""
    by_topic: dict[str, list] = defaultdict(list)
    for topic, cdr in on_disk(path):
        by_topic[topic].append(deserialize_message(cdr, MESSAGE_CLASSES[topic]))
    return by_topic


class WarmUpRecorded:
    """True once the file holds a warm-up deployed after ``since_ns`` from its first tick on.

    Every tick topic: the stamped ones hold the odometry's first stamp of that warm-up (the
    exact state at t = 0), the three without a header one more message of that state than
    before the warm-up. The file is read at most every 0.25 s.
    """

    def __init__(self, path: Path, since_ns: int, starts_before: dict[str, int]) -> None:
        self.path, self.since_ns, self.starts_before = path, since_ns, starts_before
        self.next_read_s = 0.0

    def __call__(self) -> bool:
        if time.monotonic() < self.next_read_s:
            return False
        self.next_read_s = time.monotonic() + 0.25
        recorded = flushed_messages(self.path)
        starts = zero_state_counts(recorded)
        if any(starts[name] <= self.starts_before[name] for name in self.starts_before):
            return False
        at_zero = [
            stamp_ns(m.header.stamp)
            for m in recorded[relative(topics.ODOMETRY)]
            if stamp_ns(m.header.stamp) >= self.since_ns and AT_ZERO[topics.ODOMETRY](m)
        ]
        if not at_zero:
            return False
        return all(
            any(stamp_ns(m.header.stamp) == at_zero[-1] for m in recorded[relative(topic)])
            for topic in topics.TICK_TOPICS
            if topic not in ZERO_STATE
        )


def zero_state_counts(recorded: dict[str, list]) -> dict[str, int]:
    """How many messages of each headerless tick topic hold the state at t = 0."""
    return {t.name: sum(map(AT_ZERO[t], recorded[relative(t)])) for t in ZERO_STATE}


def fly(graph: Graph, phases: list[str], values: dict) -> None:
    """One drop of the node with ``values`` set, from idle to idle."""
    assert graph.spin_until(lambda: phases and phases[-1] == 'idle', 20.0), phases
    ended = len(phases) + 1
    result = graph.set_parameters(NODE, **values)
    assert result.result.successful, result.result.reason
    reply = graph.trigger(f'{NS}/deploy')
    assert reply.success, reply.message
    assert graph.spin_until(lambda n=ended: 'idle' in phases[n:], 30.0), phases


@pytest.fixture(scope='module')
def recording(venv_bin, tmp_path_factory) -> Drops:
    directory = tmp_path_factory.mktemp('telemetry')
    node = NodeProcess(venv_bin, directory, '-r', f'__ns:={NS}')
    log = directory / 'recorder.log'
    with open(log, 'w') as out:
        recorder = subprocess.Popen(
            [os.path.join(venv_bin, 'recorder'), '--ros-args', '-r', f'__ns:={NS}']
            + ['-p', f'output_dir:={directory / "logs"}'],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    graph = Graph('telemetry_test')
    phases: list[str] = []
    diagnostics: list = []
    graph.node.create_subscription(
        String, f'{NS}/phase', lambda m: phases.append(m.data), PHASE_QOS
    )
    graph.node.create_subscription(
        topics.DIAGNOSTICS.message_class(),
        '/diagnostics',
        diagnostics.append,
        topics.qos_profile(topics.DIAGNOSTICS.qos),
    )
    try:
        # the recorder says ready: once every topic it records has a matched publisher and the
        # latched phase arrived (docs/recorder.md)
        assert graph.spin_until(
            lambda: any(line.startswith('ready:') for line in log.read_text().splitlines()),
            20.0,
        ), log.read_text()
        path = next((directory / 'logs').glob('*.mcap'))
        warm_ups = 0
        while True:  # warm-ups until one is in the file from its first tick (bounded below)
            warm_ups += 1
            assert warm_ups <= 10, 'ten warm-up drops and none recorded from its first tick'
            since = WarmUpRecorded(path, time.time_ns(), zero_state_counts(flushed_messages(path)))
            fly(graph, phases, WARM_UP)
            if graph.spin_until(since, 5.0):
                break
        for values in (DROP_A, DROP_B):
            fly(graph, phases, values)
        seen = len(diagnostics)
        assert graph.spin_until(lambda: len(diagnostics) >= seen + 2, 5.0)  # 1 Hz when idle too
    finally:
        graph.close()
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=15)
        assert node.stop(signal.SIGINT) == 0, node.output()
    assert recorder.returncode == 0, log.read_text()
    files = sorted((directory / 'logs').glob('*.mcap'))
    assert len(files) == 1
    return Drops(files[0], warm_ups + 2)


def test_every_topic_is_recorded_with_its_contract_type(recording):
    # landing is sent only when a drop lands, and these end in the air (test_node_gnc_topics)
    expected = {relative(t): t.type_name for t in topics.recorded() if t is not topics.LANDING}
    assert recording.schemas == expected


def test_every_message_of_a_tick_carries_the_odometry_stamp(recording):
    for index in (0, 1):
        drop = recording.drop(index)
        stamps = [stamp_ns(m.header.stamp) for m in drop['odometry']]
        assert len(stamps) > 300
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        for name, messages in drop.items():
            if index == 0:  # 200 Hz: nothing lost, the same stamps in the same order
                assert len(messages) == len(stamps), name
            if hasattr(messages[0], 'header'):
                own = [stamp_ns(m.header.stamp) for m in messages]
                # 1 kHz on a loaded machine may lose a message in transit (keep last 10);
                # the stamps of whatever arrived are odometry stamps all the same
                assert own == stamps if index == 0 else set(own) <= set(stamps), name


def path_angle_of(q) -> float:
    """Path angle below the horizon of the body x axis of an ENU quaternion, rad."""
    up = 2.0 * (q.x * q.z - q.y * q.w)  # z component of the rotated x axis
    return -math.asin(max(-1.0, min(1.0, up)))


#: A stamp holds a tick's simulated time to the nanosecond (epoch + round(t * 1e9), the node's
#: DropSession.stamp_ns): the time read back is within half a nanosecond of the node's.
STAMP_HALF_RESOLUTION_S = 0.5e-9


def at_time(state: DropSample, time_s: float) -> DropSample:
    """The same state at another simulated time (its stage with it)."""
    return dataclasses.replace(state, time_s=time_s, stage=drop_constants().stage_at(time_s))


def the_stamp_allows(measured: float, truth: Callable[[DropSample], float], state, rel: float):
    """Whether ``measured`` is ``truth`` of the state at a time its stamp allows, to ``rel``.

    ``truth`` is taken at both ends of the stamp's half nanosecond; early in the opening the
    riser force changes by up to 1e-7 of itself in that time, a hundred times ``rel``.
    """
    ends = [
        truth(at_time(state, max(state.time_s + d, 0.0)))
        for d in (-STAMP_HALF_RESOLUTION_S, STAMP_HALF_RESOLUTION_S)
    ]
    slack = rel * max(abs(e) for e in ends)
    return min(ends) - slack <= measured <= max(ends) + slack


def states_of(drop: dict[str, list]) -> list[DropSample]:
    """The model state of each tick, read from odometry and the float topics."""
    c = drop_constants()
    epoch = stamp_ns(drop['odometry'][0].header.stamp)
    result = []
    for odom, v, theta, force in zip(
        drop['odometry'],
        drop['velocity'],
        drop['trajectory_angle'],
        drop['opening_force'],
        strict=True,
    ):
        t = (stamp_ns(odom.header.stamp) - epoch) * 1e-9
        assert path_angle_of(odom.pose.pose.orientation) == pytest.approx(theta.data, abs=1e-12)
        result.append(
            DropSample(
                t,
                v.data,
                theta.data,
                odom.pose.pose.position.z,
                math.nan,
                math.nan,
                force.data,
                c.stage_at(t),
                False,
            )
        )
    return result


def test_imu_is_the_aerodynamic_force_over_the_mass(recording):
    drop = recording.drop(0)
    checked_inflation = 0
    m_w = INPUTS.load_mass_kg
    for state, imu, riser in zip(states_of(drop), drop['imu'], drop['riser_force'], strict=True):
        a = imu.linear_acceleration
        magnitude = math.sqrt(a.x**2 + a.y**2 + a.z**2)
        assert the_stamp_allows(
            magnitude, lambda s: math.hypot(*drag_lift_over_mass(s)), state, rel=1e-9
        ), state
        assert imu.header.frame_id == riser.header.frame_id == 'parafoil'
        force = riser.wrench.force
        assert (force.x, force.y, force.z) == pytest.approx((m_w * a.x, 0.0, m_w * a.z))
        if state.stage == 0 and state.time_s > 0.0:
            riser_n = math.hypot(force.x, force.z)
            lhs = state.opening_force_n**2 - riser_n**2
            rhs = (m_w * G0_MPS2 * math.cos(state.path_angle_rad)) ** 2
            assert lhs == pytest.approx(rhs, rel=1e-6)
            checked_inflation += 1
    assert checked_inflation > 50


def test_static_pressure_and_fix_against_the_deploy_point_track_and_wind(recording):
    drop = recording.drop(0)
    reference = simulate_drop(INPUTS)
    psi = math.radians(DROP_A['track_heading_deg'])
    lat0, lon0 = DROP_A['deploy_latitude_deg'], DROP_A['deploy_longitude_deg']
    after_10_s = 0
    for state, odom, pressure, fix in zip(
        states_of(drop), drop['odometry'], drop['static_pressure'], drop['fix'], strict=True
    ):
        assert pressure.fluid_pressure == pressure_pa(odom.pose.pose.position.z)
        assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_UNKNOWN
        t = state.time_s
        downrange = reference.state_at(t)[3]
        east, north, _ = enu_m(
            lat0, lon0, INPUTS.deploy_altitude_m, fix.latitude, fix.longitude, fix.altitude
        )
        expected = (
            downrange * math.sin(psi) + DROP_A['wind_east_mps'] * t,
            downrange * math.cos(psi) + DROP_A['wind_north_mps'] * t,
        )
        # the 2 cm docs/telemetry.md claims
        assert math.hypot(east - expected[0], north - expected[1]) < CLAIMED_FIX_ERROR_M, t
        assert fix.altitude == odom.pose.pose.position.z
        after_10_s += t >= 10.0
    assert after_10_s > 10


def by_stamp(messages: list) -> dict[int, object]:
    return {stamp_ns(m.header.stamp): m for m in messages}


def test_noise_on_the_sensors_only_with_matching_covariances(recording):
    """Drop B, paired by stamp; no wind, so the odometry's twist x is the airspeed."""
    drop = recording.drop(1)
    settings = TelemetrySettings.from_values(DROP_B)
    telemetry = Telemetry(INPUTS, settings)
    c = drop_constants()
    odometry = by_stamp(drop['odometry'])
    epoch = min(odometry)
    imus, risers = by_stamp(drop['imu']), by_stamp(drop['riser_force'])
    baros, fixes = by_stamp(drop['static_pressure']), by_stamp(drop['fix'])
    common = sorted(set(odometry) & set(imus) & set(risers) & set(baros) & set(fixes))
    accel, pressure, vertical = [], [], []
    for stamp in common:
        odom, imu, riser = odometry[stamp], imus[stamp], risers[stamp]
        baro, fix = baros[stamp], fixes[stamp]
        t = (stamp - epoch) * 1e-9
        q = odom.pose.pose.orientation
        state = DropSample(
            t,
            odom.twist.twist.linear.x,
            path_angle_of(q),
            odom.pose.pose.position.z,
            math.nan,
            math.nan,
            math.nan,
            c.stage_at(t),
            False,
        )
        truth = telemetry.sample(state)
        a = imu.linear_acceleration
        accel.append((a.x - truth.specific_force_x_mps2, a.y, a.z - truth.specific_force_z_mps2))
        pressure.append(baro.fluid_pressure - truth.static_pressure_pa)
        vertical.append(fix.altitude - state.altitude_m)
        # truth topics carry none
        riser_x = riser.wrench.force.x
        assert the_stamp_allows(
            riser_x, lambda s: telemetry.sample(s).riser_force_x_n, state, rel=1e-9
        ), state
    # 3.5 s at 1 kHz; a loaded machine skips late ticks. 1000 samples or more put 10 % at
    # 4.5 standard errors of a sample standard deviation (1 / sqrt(2 n)).
    assert len(accel) > 1000
    for column in np.array(accel).T:
        assert np.std(column) == pytest.approx(settings.imu_accel_noise_mps2, rel=0.10)
    assert np.std(pressure) == pytest.approx(settings.pressure_noise_pa, rel=0.10)
    assert np.std(vertical) == pytest.approx(settings.gnss_vertical_noise_m, rel=0.10)
    imu, baro, fix = drop['imu'][0], drop['static_pressure'][0], drop['fix'][0]
    assert list(imu.linear_acceleration_covariance)[::4] == pytest.approx([0.05**2] * 3)
    assert baro.variance == pytest.approx(10.0**2)
    assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert list(fix.position_covariance)[::4] == pytest.approx([2.5**2, 2.5**2, 5.0**2])


def test_diagnostics_at_1_hz_with_the_drop_status(recording):
    arrays = recording.topic(topics.DIAGNOSTICS)
    assert len(arrays) >= 5
    statuses = [a.status[0] for a in arrays]
    assert all(s.name == 'parafoil_opening: drop' for s in statuses)
    values = [{kv.key: kv.value for kv in s.values} for s in statuses]
    assert set(values[-1]) >= {
        'phase',
        'simulated_time_s',
        'achieved_rate_hz',
        'late_ticks',
        'drops_completed',
    }
    # the fixture flies warm-ups until one is recorded from its first tick, then A and B
    assert values[-1]['drops_completed'] == str(recording.drops_flown)
    running = [v for v in values if v['phase'] != 'idle']
    assert running, 'no status while a drop ran'
    stamps = [stamp_ns(a.header.stamp) for a in arrays]
    gaps = np.diff(stamps) * 1e-9
    assert np.median(gaps) == pytest.approx(1.0, abs=0.1)


def test_rosbags_reads_every_topic_with_the_embedded_schemas(recording):
    with AnyReader([recording.path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {t: len(m) for t, m in recording.by_topic.items()}
        first = {}
        for connection, _, raw in reader.messages():
            if connection.topic not in first:
                first[connection.topic] = reader.deserialize(raw, connection.msgtype)
    fix = first[f'{NS}/fix']
    assert fix.status.status == 0 and fix.status.service == 1  # STATUS_FIX, SERVICE_GPS
    assert fix.latitude == recording.topic(topics.FIX)[0].latitude
    assert first['/diagnostics'].status[0].values[0].key == 'phase'
    wrench = first[f'{NS}/riser_force'].wrench
    assert wrench.force.x == recording.topic(topics.RISER_FORCE)[0].wrench.force.x


def test_foxglove_layout_shows_the_fix_on_a_map_and_plots_the_specific_force(recording):
    layout = json.loads((REPO / 'config' / 'foxglove_layout.json').read_text())
    panels = layout['configById']
    maps = [c for k, c in panels.items() if k.startswith('map!')]
    assert [c['followTopic'] for c in maps] == ['/parafoil/fix']
    assert '/parafoil/fix' not in maps[0]['disabledTopics']
    paths = [s['value'] for c in panels.values() for s in c.get('paths', [])]
    assert '/parafoil/imu.linear_acceleration.x' in paths
    first = {t: m[0] for t, m in recording.by_topic.items()}
    for path in paths:
        topic, *fields = path.replace('/parafoil/', f'{NS}/', 1).split('.')
        value = first[topic]
        for name in fields:
            value = getattr(value, name)
        assert isinstance(value, (float, str)), path
