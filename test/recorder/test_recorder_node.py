"""The installed `recorder` executable against a real publisher process on a private graph.

No fixed sleeps: every wait is on a condition (a line in a process's output, a message in the
file on disk), bounded. The publisher starts when both ends of every topic matched: its own
subscription count and the recorder's `ready:`; it says DONE when every message was
acknowledged, so a SIGINT then loses nothing. Counts are compared between what was published
and what was recorded; timings are in bench/bench_recorder.py.
"""

from dataclasses import dataclass
import json
import os
from pathlib import Path
import signal
import struct
import subprocess
import sys
import time

from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_structure import check as check_structure
from node_helpers import SUITE_TWIN_WATCH_S
from paths import TEST_DIR
import pytest
from recording_helpers import on_disk
from rosbags.highlevel import AnyReader
from suite_groups import ROS_GRAPH
import yaml

from parafoil_sim import message_definitions, topics
from parafoil_sim.cli import ExitStatus
from parafoil_sim.model import OpeningInputs

pytestmark = ROS_GRAPH

PUBLISHER = str(TEST_DIR / 'recorder_publisher.py')
NS = '/parafoil'
# What test/recorder_publisher.py publishes: every topic the recorder records by default.
TOPICS = {t.name: t.type_name for t in topics.recorded()}
RATE_HZ = 1000
COUNT = 3000  # 3 s at the node's maximum rate
# The test publisher publishes from its own thread (Fast DDS synchronous mode), so what it counts
# as published has reached the transport. In the default asynchronous mode a sender thread
# starved of CPU on a loaded machine lets keep-last-10 overwrite samples before they leave the
# publisher: a loss upstream of any subscriber, which this test is not about.
PUBLISHER_ENV = dict(os.environ, RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')


class Processes:
    """Child processes with their output in files; all killed at teardown."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.started: list[tuple[subprocess.Popen, Path]] = []

    def spawn(self, name: str, cmd: list[str]) -> subprocess.Popen:
        log = self.directory / f'{name}.log'
        env = PUBLISHER_ENV if cmd[:2] == [sys.executable, PUBLISHER] else None
        with open(log, 'w') as out:
            proc = subprocess.Popen(
                cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.PIPE, env=env
            )
        self.started.append((proc, log))
        return proc

    def ready_count(self, rec: subprocess.Popen) -> int:
        """Lines of the recorder's output that begin with `ready:`."""
        return sum(line.startswith('ready:') for line in self.log(rec).splitlines())

    def wait_ready(self, rec: subprocess.Popen, count: int = 1, timeout: float = 30) -> None:
        """Wait for the recorder's ``count``-th `ready:` line."""
        deadline = time.monotonic() + timeout
        while self.ready_count(rec) < count:
            assert time.monotonic() < deadline and rec.poll() is None, self.log(rec)
            time.sleep(0.05)

    def go(self, proc: subprocess.Popen) -> None:
        """Start a publisher spawned with --go-on-stdin."""
        proc.stdin.write(b'go\n')
        proc.stdin.flush()

    def start_when_matched(self, rec: subprocess.Popen, pub: subprocess.Popen) -> None:
        """Both ends matched: the recorder's `ready:`, the publisher's MATCHED; then go."""
        self.wait_ready(rec)
        self.wait_for(pub, 'MATCHED', timeout=30)
        self.go(pub)

    def finish(self, rec: subprocess.Popen, pub: subprocess.Popen, sig=signal.SIGINT) -> int:
        """Wait for DONE (every message acknowledged), stop the recorder, then the publisher."""
        done = self.wait_for(pub, 'DONE', timeout=90)
        assert 'NOT ACKED' not in done, done
        rec.send_signal(sig)
        returncode = rec.wait(timeout=20)
        pub.send_signal(signal.SIGTERM)
        pub.wait(timeout=10)
        return returncode

    def log(self, proc: subprocess.Popen) -> str:
        return next(log for p, log in self.started if p is proc).read_text()

    def wait_for(self, proc: subprocess.Popen, text: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            out = self.log(proc)
            if text in out:
                return out
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f'{text!r} not seen in time:\n{self.log(proc)}')

    def close(self) -> None:
        for proc, _ in self.started:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)


@pytest.fixture
def procs(tmp_path):
    p = Processes(tmp_path)
    yield p
    p.close()


def wait_on_disk(path: Path, enough, timeout: float) -> list[tuple[str, bytes]]:
    """Wait until the messages in the file's complete chunks satisfy ``enough``."""
    deadline = time.monotonic() + timeout
    while True:
        messages = on_disk(path) if path.exists() else []
        if enough(messages):
            return messages
        assert time.monotonic() < deadline, f'{len(messages)} messages on disk, not enough'
        time.sleep(0.05)


def float64(cdr: bytes) -> float:
    return struct.unpack_from('<d', cdr, 4)[0]


def recorder_cmd(venv_bin: str, output_dir: Path, *params: str) -> list[str]:
    cmd = [os.path.join(venv_bin, 'recorder'), '--ros-args', '-r', f'__ns:={NS}']
    cmd += ['-p', f'output_dir:={output_dir}']
    for param in params:
        cmd += ['-p', param]
    return cmd


def publisher_cmd(*args: str) -> list[str]:
    return [sys.executable, PUBLISHER, *args, '--ros-args', '-r', f'__ns:={NS}']


def published(log: str) -> dict[str, int]:
    counts = {}
    for line in log.splitlines():
        if line.startswith('PUBLISHED '):
            _, topic, n = line.split()
            counts[topic if topic.startswith('/') else f'{NS}/{topic}'] = int(n)
    return counts


def only_file(directory: Path) -> Path:
    files = sorted(directory.glob('*.mcap'))
    assert len(files) == 1, files
    return files[0]


@dataclass
class Recording:
    path: Path
    published: dict[str, int]
    returncode: int
    log: str


@pytest.fixture(scope='module')
def recording(tmp_path_factory, venv_bin) -> Recording:
    """One run: recorder (defaults from the installed config) + a 1000 Hz publisher, SIGINT."""
    directory = tmp_path_factory.mktemp('recording')
    p = Processes(directory)
    try:
        params_file = os.path.join(
            get_package_share_directory('parafoil_sim'), 'config', 'recorder.yaml'
        )
        cmd = recorder_cmd(venv_bin, directory / 'logs')
        cmd[2:2] = ['--params-file', params_file]
        rec = p.spawn('recorder', cmd)
        pub = p.spawn(
            'publisher',
            publisher_cmd('--rate', str(RATE_HZ), '--count', str(COUNT), '--go-on-stdin'),
        )
        p.start_when_matched(rec, pub)
        returncode = p.finish(rec, pub)
        return Recording(
            only_file(directory / 'logs'), published(p.log(pub)), returncode, p.log(rec)
        )
    finally:
        p.close()


def test_sigint_leaves_a_finished_indexed_file(recording):
    assert recording.returncode == 0, recording.log
    assert 'Traceback' not in recording.log
    with open(recording.path, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    assert summary is not None
    assert summary.chunk_indexes and summary.statistics
    assert all(c.compression == 'zstd' for c in summary.chunk_indexes)
    assert sum(summary.statistics.channel_message_counts.values()) == sum(
        recording.published.values()
    )


def test_every_message_at_1000_hz_is_in_the_file(recording):
    # every topic of the contract; the latched phase once per 100 ticks
    assert recording.published == {
        (t.name if t.name.startswith('/') else f'{NS}/{t.name}'): (
            COUNT // 100 if t.qos.transient_local else COUNT
        )
        for t in topics.recorded()
    }
    with open(recording.path, 'rb') as f:
        summary = make_reader(f).get_summary()
    counts = {
        summary.channels[cid].topic: n
        for cid, n in summary.statistics.channel_message_counts.items()
    }
    assert counts == recording.published


def expected_values(topic: str) -> list:
    n = COUNT
    if topic == 'velocity':
        return [float(i) for i in range(n)]
    if topic == 'trajectory_angle':
        return [i / 1000.0 for i in range(n)]
    if topic == 'opening_force':
        return [2.0 * i for i in range(n)]
    if topic == 'odometry':
        return [(float(i), i // 1000, (i % 1000) * 1_000_000, 'map') for i in range(n)]
    if topic == 'phase':
        return [f'p{i // 100}' for i in range(0, n, 100)]
    return [(i // 1000, (i % 1000) * 1_000_000) for i in range(n)]  # telemetry: the stamp


def value_of(topic: str, msg) -> object:
    if topic == 'odometry':
        stamp = msg.header.stamp
        return (msg.pose.pose.position.x, stamp.sec, stamp.nanosec, msg.header.frame_id)
    if hasattr(msg, 'header'):
        return (msg.header.stamp.sec, msg.header.stamp.nanosec)
    return msg.data


def test_mcap_reader_with_embedded_schemas_only(recording):
    """What Foxglove does: decode with the schema text in the file, no ROS types of ours."""
    values = {t: [] for t in TOPICS}
    with open(recording.path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic.removeprefix(NS + '/')
            assert schema.name == TOPICS[topic]
            assert schema.encoding == 'ros2msg'
            assert channel.message_encoding == 'cdr'
            assert 0 < message.publish_time <= message.log_time  # sent before received
            values[topic].append(value_of(topic, msg))
    for topic in TOPICS:
        assert values[topic] == expected_values(topic), topic


def test_rosbags_reads_it_without_a_typestore_of_ours(recording):
    values = {t: [] for t in TOPICS}
    with AnyReader([recording.path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == recording.published
        for connection, _, raw in reader.messages():
            topic = connection.topic.removeprefix(NS + '/')
            assert connection.msgtype == TOPICS[topic]
            values[topic].append(value_of(topic, reader.deserialize(raw, connection.msgtype)))
    for topic in TOPICS:
        assert values[topic] == expected_values(topic), topic


def test_channels_carry_rosbag2_metadata(recording):
    with open(recording.path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    for channel in summary.channels.values():
        type_name = TOPICS[channel.topic.removeprefix(NS + '/')]
        assert channel.metadata['topic_type_hash'] == message_definitions.type_hash(type_name)
        assert summary.schemas[channel.schema_id].data.decode() == (
            message_definitions.message_definition(type_name)
        )
        offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert len(offered) == 1
        assert offered[0]['reliability'] == 'reliable'
        latched = channel.topic.endswith('/phase')
        assert offered[0]['durability'] == ('transient_local' if latched else 'volatile')
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert bag['message_count'] == sum(recording.published.values())
    assert {
        t['topic_metadata']['name']: t['message_count'] for t in bag['topics_with_message_count']
    } == recording.published


def test_foxglove_layout_paths_resolve_in_the_recording(recording):
    """Every message path of the layout names a recorded topic and a field its messages have."""
    layout = json.loads((TEST_DIR.parent / 'config' / 'foxglove_layout.json').read_text())
    paths = []
    for config in layout['configById'].values():
        paths += [series['value'] for series in config.get('paths', [])]
        if 'xAxisPath' in config:
            paths.append(config['xAxisPath']['value'])
    assert {p.split('.')[0] for p in paths} >= {
        f'{NS}/velocity',
        f'{NS}/trajectory_angle',
        f'{NS}/opening_force',
        f'{NS}/phase',
    }
    first = {}
    with open(recording.path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            first.setdefault(channel.topic, msg)
    for path in paths:
        topic, *fields = path.split('.')
        if topic.removeprefix(f'{NS}/') not in TOPICS:
            continue  # telemetry: test_telemetry_node.py resolves those in a node's recording
        value = first[topic]
        for name in fields:
            value = getattr(value, name)
        assert isinstance(value, (float, str)), path


def test_sigterm_leaves_a_finished_indexed_file(procs, tmp_path, venv_bin):
    rec = procs.spawn(
        'recorder',
        recorder_cmd(venv_bin, tmp_path / 'logs', 'compression:=lz4', *VELOCITY_ONLY),
    )
    pub = procs.spawn(
        'publisher',
        publisher_cmd('--rate', '500', '--count', '300', '--topics', 'velocity', '--go-on-stdin'),
    )
    procs.start_when_matched(rec, pub)
    assert procs.finish(rec, pub, signal.SIGTERM) == 0, procs.log(rec)
    assert 'Traceback' not in procs.log(rec)
    path = only_file(tmp_path / 'logs')
    assert check_structure(str(path)).problems == []
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {'lz4'}
        values = [m.data for _, _, _, m in reader.iter_decoded_messages()]
    assert values == [float(i) for i in range(300)]


VELOCITY_ONLY = ('topics:=[velocity]', 'types:=[std_msgs/msg/Float64]')
VELOCITY_AND_PHASE = (
    'topics:=[velocity, phase]',
    'types:=[std_msgs/msg/Float64, std_msgs/msg/String]',
)


def test_sigkill_then_recover_keeps_every_message_of_a_complete_chunk(procs, tmp_path, venv_bin):
    """What a complete chunk on disk held before the SIGKILL is all in the recovered file."""
    rec = procs.spawn('recorder', recorder_cmd(venv_bin, tmp_path / 'logs', *VELOCITY_ONLY))
    pub = procs.spawn(
        'publisher',
        publisher_cmd(
            '--rate', str(RATE_HZ), '--count', '0', '--topics', 'velocity', '--go-on-stdin'
        ),
    )
    procs.start_when_matched(rec, pub)
    cut = only_file(tmp_path / 'logs')
    seen = wait_on_disk(cut, lambda m: len(m) >= 1000, timeout=30)
    rec.kill()
    rec.wait(timeout=10)
    pub.send_signal(signal.SIGTERM)
    pub.wait(timeout=10)
    with open(cut, 'rb') as f, pytest.raises(Exception):  # noqa: B017 - really cut: no footer
        make_reader(f).get_summary()

    out = tmp_path / 'recovered.mcap'
    recovery = subprocess.run(
        [os.path.join(venv_bin, 'recorder'), '--recover', str(cut), str(out)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert recovery.returncode == 0, recovery.stderr
    assert check_structure(str(out)).problems == []
    with open(out, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_summary().chunk_indexes
        values = [m.data for _, _, _, m in reader.iter_decoded_messages()]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert values == [float(i) for i in range(len(values))]  # in order, no gap
    assert len(values) >= len(seen)  # every message of a chunk that was on disk
    assert bag['ros_distro'] in ('jazzy', 'kilted', 'humble')  # kept from the cut file


def test_latched_phase_is_recorded_when_the_recorder_starts_late(procs, tmp_path, venv_bin):
    pub = procs.spawn(
        'publisher',
        publisher_cmd('--count', '1', '--topics', 'velocity,phase', '--wait-subscribers', '0'),
    )
    procs.wait_for(pub, 'DONE', timeout=30)
    rec = procs.spawn(
        'recorder',
        recorder_cmd(
            venv_bin,
            tmp_path / 'logs',
            *VELOCITY_AND_PHASE,
            'transient_local_topics:=[phase]',
        ),
    )
    procs.wait_ready(rec)
    path = only_file(tmp_path / 'logs')
    wait_on_disk(path, lambda m: any(t == f'{NS}/phase' for t, _ in m), timeout=30)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=10) == 0, procs.log(rec)
    with AnyReader([path]) as reader:
        got = {c.topic: reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()}
    # The latched phase arrives late; the volatile velocity sent before the start does not.
    assert got == {f'{NS}/phase': 'p0'}


def test_a_best_effort_publisher_is_recorded_after_the_request_is_relaxed(
    procs, tmp_path, venv_bin
):
    rec = procs.spawn('recorder', recorder_cmd(venv_bin, tmp_path / 'logs', *VELOCITY_ONLY))
    pub = procs.spawn(
        'publisher',
        publisher_cmd(
            '--rate',
            '100',
            '--count',
            '100',
            '--topics',
            'velocity',
            '--best-effort',
            '--go-on-stdin',
        ),
    )
    procs.start_when_matched(rec, pub)
    assert 'offers best_effort, volatile' in procs.log(rec)
    path = only_file(tmp_path / 'logs')
    wait_on_disk(path, lambda m: len(m) >= 100, timeout=30)  # best effort: localhost, 100 Hz
    assert procs.finish(rec, pub) == 0, procs.log(rec)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        channel = next(iter(reader.get_summary().channels.values()))
        values = [m.data for _, _, _, m in reader.iter_decoded_messages()]
    assert values == [float(i) for i in range(100)]
    offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
    assert [q['reliability'] for q in offered] == ['best_effort']


def test_recording_passes_the_structural_check(recording):
    structure = check_structure(str(recording.path))
    assert structure.problems == []
    assert structure.messages == sum(recording.published.values())


def test_ready_waits_for_every_topic_and_comes_again_after_a_late_publisher(
    procs, tmp_path, venv_bin
):
    rec = procs.spawn(
        'recorder',
        recorder_cmd(
            venv_bin,
            tmp_path / 'logs',
            *VELOCITY_AND_PHASE,
        ),
    )
    first = procs.spawn('publisher', publisher_cmd('--count', '0', '--topics', 'velocity'))
    procs.wait_for(first, 'MATCHED', timeout=30)
    procs.wait_for(rec, f'{NS}/velocity: 1 matched', timeout=30)
    assert procs.ready_count(rec) == 0  # phase has no publisher yet
    second = procs.spawn('publisher_2', publisher_cmd('--count', '0', '--topics', 'phase'))
    procs.wait_ready(rec)
    second.send_signal(signal.SIGTERM)
    second.wait(timeout=10)
    procs.wait_for(rec, 'not ready: no publisher of /parafoil/phase', timeout=30)
    third = procs.spawn('publisher_3', publisher_cmd('--count', '0', '--topics', 'phase'))
    procs.wait_ready(rec, count=2)
    for proc in (third, first):
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=10) == 0, procs.log(rec)


def test_ready_waits_for_the_latched_message_once_every_topic_matched(procs, tmp_path, venv_bin):
    """A matched count is the recorder's side only; the latched message shows the other side.

    The publisher holds its latched phase back until the go: every topic is matched on both
    sides (its MATCHED, the recorder's wait in the log), yet no `ready:` until 'p0' arrives.
    """
    rec = procs.spawn(
        'recorder',
        recorder_cmd(
            venv_bin,
            tmp_path / 'logs',
            *VELOCITY_AND_PHASE,
        ),
    )
    pub = procs.spawn(
        'publisher',
        publisher_cmd(
            '--count', '1', '--topics', 'velocity,phase', '--latched-on-go', '--go-on-stdin'
        ),
    )
    procs.wait_for(pub, 'MATCHED', timeout=30)
    procs.wait_for(rec, f'waiting for the latched message of {NS}/phase', timeout=30)
    assert procs.ready_count(rec) == 0  # and none can come: 'p0' is sent at the go
    procs.go(pub)
    procs.wait_ready(rec)
    assert procs.finish(rec, pub) == 0, procs.log(rec)
    with AnyReader([only_file(tmp_path / 'logs')]) as reader:
        got = {c.topic: reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()}
    assert got == {f'{NS}/velocity': 0.0, f'{NS}/phase': 'p0'}


def drop_ended(messages: list[tuple[str, bytes]]) -> bool:
    phases = [cdr for topic, cdr in messages if topic == f'{NS}/phase']
    return any(b'gliding' in a and b'idle' in b for a, b in zip(phases, phases[1:], strict=False))


#: The node's watch for a twin in each run: its default (5 s, the node's publishers come up
#: well after the recorder's readers) once, then none (the node's and the recorder's
#: endpoints come up together, as the suite starts its nodes: node_helpers).
WATCHES = (None, SUITE_TWIN_WATCH_S, SUITE_TWIN_WATCH_S)


@pytest.mark.parametrize('twin_watch_s', WATCHES, ids=['default-watch', 'no-watch', 'no-watch-2'])
def test_a_deploy_after_ready_is_recorded_from_t0(procs, tmp_path, venv_bin, twin_watch_s):
    """Recorder and node started together, deploy as soon as `ready:`: the drop from t = 0."""
    ns = ['--ros-args', '-r', f'__ns:={NS}', '-p', 'glide_duration_s:=0.5']
    if twin_watch_s is not None:
        ns += ['-p', f'twin_watch_s:={twin_watch_s!r}']
    node = procs.spawn('node', [os.path.join(venv_bin, 'opening_node'), *ns])
    rec = procs.spawn('recorder', recorder_cmd(venv_bin, tmp_path / 'logs'))
    procs.wait_ready(rec, timeout=60)
    deploy = subprocess.run(
        [os.path.join(venv_bin, 'deploy'), '--node', f'{NS}/parafoil_opening', '--wait']
        + ['--timeout-s', '60'],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert deploy.returncode == 0, deploy.stderr
    reply = deploy.stdout
    path = only_file(tmp_path / 'logs')
    wait_on_disk(path, drop_ended, timeout=60)  # the 'idle' after 'gliding' is on disk
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=20) == 0, procs.log(rec)
    node.send_signal(signal.SIGINT)
    node.wait(timeout=20)

    odometry, forces, phases = [], [], []
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic.removeprefix(NS + '/')
            if topic == 'odometry':
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                odometry.append((stamp, msg))
            elif topic == 'opening_force':
                forces.append(msg.data)
            elif topic == 'phase':
                phases.append(msg.data)
    inputs = OpeningInputs()
    first_stamp, first = odometry[0]
    assert first_stamp == min(s for s, _ in odometry)  # the deploy's own message comes first
    assert first.pose.pose.position.x == 0.0  # the state at t = 0: at the deploy point,
    assert first.pose.pose.position.z == inputs.deploy_altitude_m  # at its altitude,
    assert first.twist.twist.linear.x == inputs.deploy_speed_mps  # at the deploy speed
    assert len(forces) == len(odometry)  # one force per tick
    assert phases[:2] == ['idle', 'initial_inflation']
    assert phases[-2:] == ['gliding', 'idle']
    # The peak: ticks on both sides of the predicted peak time, and the recorded maximum at
    # least what the deploy client saw on its own subscription.
    peak_time_s = float(reply.split(' at ')[1].split(' s')[0])
    times = [(s - first_stamp) * 1e-9 for s, _ in odometry]
    assert min(times) < peak_time_s < max(times)
    seen = float(reply.split('largest opening force seen ')[1].split(' N')[0])
    seen_count = int(reply.split(' in ')[-1].split(' messages')[0])
    assert round(max(forces), 1) >= seen
    assert len(forces) >= seen_count
    assert check_structure(str(path)).problems == []


@pytest.mark.parametrize(
    ('params', 'named'),
    [
        (
            ['topics:=[velocity, odometry]', 'types:=[std_msgs/msg/Float64, nope_msgs/msg/Thing]'],
            'nope_msgs/msg/Thing',
        ),
        (['compression:=brotli'], 'brotli'),
        (['output_dir:={blocker}/sub'], '{blocker}/sub'),
        (['topics:=[velocity, odometry]', 'types:=[std_msgs/msg/Float64]'], 'types'),
        (['flush_period_s:=5.0'], 'flush_period_s'),
        (['topics:=[]', 'types:=[]'], "parameter 'topics' is empty"),
        (['topics:=[]'], "parameter 'topics' is empty"),
        (['file_prefix:=a/b'], "parameter 'file_prefix'"),
        (['history_depth:=0'], "parameter 'history_depth' = 0 messages is outside"),
        (['output_dri:=elsewhere'], "unknown parameter 'output_dri'; did you mean 'output_dir'?"),
        (['use_sim_time:=maybe'], "'use_sim_time'"),
        (['output_dir:={blocker}_dir/' + 'y' * 300], "parameter 'output_dir'"),
    ],
    ids=[
        'unknown-type',
        'unknown-compression',
        'unwritable-output-dir',
        'types-length',
        'flush-period-out-of-range',
        'empty-topics-and-types',
        'empty-topics',
        'prefix-with-a-slash',
        'history-depth-out-of-range',
        'misspelled-name',
        'use-sim-time-of-the-wrong-type',
        'output-dir-name-too-long',
    ],
)
def test_bad_input_fails_at_start_naming_it(tmp_path, venv_bin, params, named):
    blocker = tmp_path / 'a_file'
    blocker.write_text('a file, so nothing can be created under it')
    params = [p.format(blocker=blocker) for p in params]
    # A later -p overrides the default output_dir given first.
    cmd = recorder_cmd(venv_bin, tmp_path / 'logs', *params)
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    assert result.returncode == ExitStatus.BAD_INPUT, result.stderr
    assert named.format(blocker=blocker) in result.stderr
    assert 'Traceback' not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert list(tmp_path.rglob('*.mcap')) == []
    assert list(tmp_path.iterdir()) == [blocker]  # no directory left, output_dir's or a parent


def test_a_refused_start_leaves_no_directory_it_made(tmp_path, venv_bin):
    # The file name (prefix, time stamp) is longer than a file name may be: the file cannot be
    # created, after output_dir and its missing parents were.
    made = tmp_path / 'new'
    cmd = recorder_cmd(venv_bin, made / 'deeper' / 'logs', f'file_prefix:={"x" * 300}')
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    assert result.returncode == ExitStatus.BAD_INPUT, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "'file_prefix'" in lines[0], lines
    assert not made.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_tilde_in_output_dir_is_the_home_directory_and_an_integer_period_a_float(
    procs, tmp_path, venv_bin
):
    # rcl passes a params file's `output_dir: ~/logs` on as it is; no shell expands it
    home = tmp_path / 'home'
    home.mkdir()
    # and an integer for a floating-point setting is that number, as for the node
    cmd = recorder_cmd(
        venv_bin, '~/logs', 'topics:=[phase]', 'types:=[std_msgs/msg/String]', 'flush_period_s:=1'
    )
    with open(tmp_path / 'recorder.log', 'w') as out:
        rec = subprocess.Popen(
            cmd,
            stdout=out,
            stderr=subprocess.STDOUT,
            cwd=tmp_path,
            env=dict(os.environ, HOME=str(home)),
        )
    procs.started.append((rec, tmp_path / 'recorder.log'))
    procs.wait_for(rec, 'subscribed to 1 topics', timeout=30)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=20) == ExitStatus.OK, procs.log(rec)
    assert len(list((home / 'logs').glob('*.mcap'))) == 1
    assert not (tmp_path / '~').exists()
    assert 'flushed every 1 s' in procs.log(rec)


def test_an_empty_transient_local_list_subscribes_every_topic_volatile(procs, tmp_path, venv_bin):
    rec = procs.spawn(
        'recorder',
        recorder_cmd(
            venv_bin,
            tmp_path / 'logs',
            'topics:=[phase]',
            'types:=[std_msgs/msg/String]',
            'transient_local_topics:=[]',
        ),
    )
    procs.wait_for(rec, 'subscribed to 1 topics', timeout=30)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=20) == ExitStatus.OK, procs.log(rec)
    assert 'Traceback' not in procs.log(rec)
