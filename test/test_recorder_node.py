"""The installed `recorder` executable against a real publisher process on a private graph."""

from dataclasses import dataclass
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rosbags.highlevel import AnyReader
import yaml

from parafoil_sim import topics
from parafoil_sim.recorder import message_definitions

HERE = Path(__file__).resolve().parent
PUBLISHER = str(HERE / 'recorder_publisher.py')
NS = '/parafoil'
# What test/recorder_publisher.py publishes: the five state topics of the contract.
TOPICS = {t.name: t.type_name for t in topics.STATE_TOPICS}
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
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
        self.started.append((proc, log))
        return proc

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
            counts[f'{NS}/{topic}'] = int(n)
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
        pub = p.spawn('publisher', publisher_cmd('--rate', str(RATE_HZ), '--count', str(COUNT)))
        assert pub.wait(timeout=25) == 0, p.log(pub)
        time.sleep(0.5)
        rec.send_signal(signal.SIGINT)
        returncode = rec.wait(timeout=10)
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
    assert recording.published == {
        f'{NS}/velocity': COUNT,
        f'{NS}/trajectory_angle': COUNT,
        f'{NS}/opening_force': COUNT,
        f'{NS}/odometry': COUNT,
        f'{NS}/phase': COUNT // 100,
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
    return [f'p{i // 100}' for i in range(0, n, 100)]


def value_of(topic: str, msg) -> object:
    if topic == 'odometry':
        stamp = msg.header.stamp
        return (msg.pose.pose.position.x, stamp.sec, stamp.nanosec, msg.header.frame_id)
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
            assert 0 < message.publish_time <= message.log_time
            assert message.log_time - message.publish_time < 5_000_000_000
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
    layout = json.loads((HERE.parent / 'config' / 'foxglove_layout.json').read_text())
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
    rec = procs.spawn('recorder', recorder_cmd(venv_bin, tmp_path / 'logs', 'compression:=lz4'))
    pub = procs.spawn(
        'publisher', publisher_cmd('--rate', '500', '--count', '300', '--topics', 'velocity')
    )
    assert pub.wait(timeout=20) == 0, procs.log(pub)
    time.sleep(0.3)
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(timeout=10) == 0, procs.log(rec)
    assert 'Traceback' not in procs.log(rec)
    with open(only_file(tmp_path / 'logs'), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {'lz4'}
        values = [m.data for _, _, _, m in reader.iter_decoded_messages()]
    assert values == [float(i) for i in range(300)]


def test_sigkill_then_recover_keeps_everything_before_the_last_flush(procs, tmp_path, venv_bin):
    flush_period_s = 0.5
    rec = procs.spawn(
        'recorder',
        recorder_cmd(
            venv_bin,
            tmp_path / 'logs',
            f'flush_period_s:={flush_period_s}',
            'topics:=[velocity]',
            'types:=[std_msgs/msg/Float64]',
        ),
    )
    pub = procs.spawn(
        'publisher', publisher_cmd('--rate', str(RATE_HZ), '--count', '0', '--topics', 'velocity')
    )
    procs.wait_for(pub, 'SENT 2500 ', timeout=20)
    killed_at = time.time_ns()
    rec.kill()
    rec.wait(timeout=10)
    pub.send_signal(signal.SIGTERM)
    pub.wait(timeout=10)
    cut = only_file(tmp_path / 'logs')
    with open(cut, 'rb') as f, pytest.raises(Exception):  # noqa: B017 - really cut: no footer
        make_reader(f).get_summary()

    out = tmp_path / 'recovered.mcap'
    recovery = subprocess.run(
        [os.path.join(venv_bin, 'recorder'), '--recover', str(cut), str(out)],
        capture_output=True,
        text=True,
        timeout=20,
    )
    assert recovery.returncode == 0, recovery.stderr
    with open(out, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_summary().chunk_indexes
        values = [m.data for _, _, _, m in reader.iter_decoded_messages()]
    assert values == [float(i) for i in range(len(values))]
    # Every message sent more than one flush period (plus delivery slack) before the kill.
    must_have = 0
    for line in procs.log(pub).splitlines():
        if line.startswith('SENT '):
            _, sent, stamp = line.split()
            if int(stamp) <= killed_at - int((flush_period_s + 0.25) * 1e9):
                must_have = int(sent)
    assert must_have >= 1000
    assert len(values) >= must_have


def test_latched_phase_is_recorded_when_the_recorder_starts_late(procs, tmp_path, venv_bin):
    pub = procs.spawn(
        'publisher',
        publisher_cmd(
            '--count',
            '1',
            '--topics',
            'velocity,phase',
            '--wait-subscribers',
            '0',
            '--linger',
            '15',
        ),
    )
    procs.wait_for(pub, 'DONE', timeout=15)
    rec = procs.spawn('recorder', recorder_cmd(venv_bin, tmp_path / 'logs'))
    procs.wait_for(rec, f'subscribed to {NS}/phase', timeout=15)
    time.sleep(1.0)
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=10) == 0, procs.log(rec)
    with AnyReader([only_file(tmp_path / 'logs')]) as reader:
        got = {c.topic: reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()}
    # The latched phase arrives late; the volatile velocity sent before the start does not.
    assert got == {f'{NS}/phase': 'p0'}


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
    ],
    ids=[
        'unknown-type',
        'unknown-compression',
        'unwritable-output-dir',
        'types-length',
        'flush-period-out-of-range',
    ],
)
def test_bad_input_fails_at_start_naming_it(tmp_path, venv_bin, params, named):
    blocker = tmp_path / 'a_file'
    blocker.write_text('a file, so nothing can be created under it')
    params = [p.format(blocker=blocker) for p in params]
    # A later -p overrides the default output_dir given first.
    cmd = recorder_cmd(venv_bin, tmp_path / 'logs', *params)
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    assert result.returncode == 2, result.stderr
    assert named.format(blocker=blocker) in result.stderr
    assert 'Traceback' not in result.stderr
    assert list(tmp_path.rglob('*.mcap')) == []
