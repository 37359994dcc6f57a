"""A full disk: one line on stderr, exit status 4, nothing lost that reached a complete chunk.

On a small filesystem the test makes (a tmpfs: CI runs as root) where mounting is permitted;
else the same runs of the installed recorder with its file opened through
:class:`FullAfter`, a file object that fails with ENOSPC past a byte limit as a full disk
does (a partial write, then the error). The writer itself is tested against that file object
in any case.
"""

import errno
import io
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_structure import check as check_structure
from paths import TEST_DIR
import pytest
from rclpy.serialization import serialize_message
from recording_helpers import add_typed_channel, on_disk
from std_msgs.msg import Float64
from suite_groups import ROS_GRAPH
from test_recorder_node import (
    float64,
    NS,
    only_file,
    Processes,
    publisher_cmd,
    recorder_cmd,
)

from parafoil_sim.cli import ExitStatus
from parafoil_sim.recorder.mcap_file import McapRecording, RecordingWriteError
from parafoil_sim.recorder.recover import recover

pytestmark = ROS_GRAPH

DISK_BYTES = 2 * 1024 * 1024
CHUNK_BYTES = 64 * 1024


class FullAfter(io.FileIO):
    """A new file whose writes fail with ENOSPC once ``limit`` bytes are in it."""

    def __init__(self, path: str, limit: int) -> None:
        super().__init__(path, 'xb')
        self.limit = limit

    def write(self, data) -> int:
        room = self.limit - self.tell()
        if room <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return super().write(memoryview(data)[:room])


def full_after(limit: int):
    return lambda path: FullAfter(path, limit)


def velocities(path: Path) -> list[float]:
    """Every velocity a streaming reader gets from the file, cut or finished."""
    return [float64(cdr) for topic, cdr in on_disk(path) if topic.endswith('velocity')]


def start(path: Path, limit: int) -> tuple[McapRecording, int]:
    rec = McapRecording(
        str(path), compression='none', chunk_size=1 << 20, fsync=False, open_file=full_after(limit)
    )
    cid = add_typed_channel(rec, '/velocity', 'std_msgs/msg/Float64')
    return rec, cid


def record_until_full(rec: McapRecording, cid: int, per_flush: int) -> int:
    """Write and flush until the disk is full; return the messages of the complete chunks."""
    kept = 0
    for i in range(1_000_000):
        rec.write(cid, 1000 + i, 1000 + i, serialize_message(Float64(data=float(i))), i)
        if (i + 1) % per_flush == 0:
            try:
                rec.flush()
            except RecordingWriteError as error:
                assert error.errno == errno.ENOSPC
                assert error.lost == per_flush
                return kept
            kept = i + 1
    raise AssertionError('the disk never filled')


@pytest.mark.parametrize(
    ('per_flush', 'summary_fits'),
    [(200, True), (5, False)],
    ids=['room-for-the-summary-after-the-cut', 'no-room-for-the-summary'],
)
def test_full_disk_keeps_every_complete_chunk(tmp_path, per_flush, summary_fits):
    # A big chunk cut back frees room for the summary; many small ones leave none.
    path = tmp_path / 'full.mcap'
    rec, cid = start(path, limit=20_000)
    kept = record_until_full(rec, cid, per_flush)
    assert kept > 0
    assert velocities(path) == [float(i) for i in range(kept)]  # readable before close
    with pytest.raises(RecordingWriteError):  # no message is taken after the failure
        rec.write(cid, 0, 0, b'', 0)
    assert rec.close() is summary_fits
    assert velocities(path) == [float(i) for i in range(kept)]
    if summary_fits:
        assert check_structure(str(path)).problems == []
        with open(path, 'rb') as f:
            assert make_reader(f).get_summary().statistics.message_count == kept
    out = tmp_path / 'recovered.mcap'
    report = recover(str(path), str(out))
    assert report.messages == kept
    assert check_structure(str(out)).problems == []
    assert velocities(out) == [float(i) for i in range(kept)]


def test_full_disk_at_start_leaves_no_file(tmp_path):
    with pytest.raises(OSError) as error:
        start(tmp_path / 'never.mcap', limit=0)
    assert error.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def small_disk(tmp_path):
    """A DISK_BYTES tmpfs, or None where mounting is not permitted (then FullAfter serves)."""
    mount = tmp_path / 'disk'
    mount.mkdir()
    made = subprocess.run(
        ['mount', '-t', 'tmpfs', '-o', f'size={DISK_BYTES}', 'tmpfs', str(mount)],
        capture_output=True,
    )
    if made.returncode != 0:
        yield None
        return
    try:
        yield mount
    finally:
        subprocess.run(['umount', '-l', str(mount)], check=False)


def full_disk_recorder(venv_bin: str, disk: Path | None, logs: Path, limit: int, *params):
    """The recorder command: on the small disk, or with its file opened through FullAfter."""
    params = (*params, f'chunk_size_bytes:={CHUNK_BYTES}', 'compression:=none')
    if disk is not None:
        return recorder_cmd(venv_bin, disk / 'logs', *params)
    cmd = recorder_cmd(venv_bin, logs, *params)
    run = (
        'import sys; sys.path.insert(0, sys.argv.pop(1)); '
        'import test_recorder_disk_full as t; import parafoil_sim.recorder.mcap_file as m; '
        f'm.create_exclusive = t.full_after({limit}); '
        'from parafoil_sim.recorder.recorder_node import main; sys.exit(main())'
    )
    return [sys.executable, '-c', run, str(TEST_DIR), *cmd[1:]]


@pytest.fixture
def procs(tmp_path):
    p = Processes(tmp_path)
    yield p
    p.close()


def test_recorder_on_a_full_disk_exits_4_with_one_line(procs, small_disk, tmp_path, venv_bin):
    logs = tmp_path / 'logs'
    rec = procs.spawn(
        'recorder',
        full_disk_recorder(
            venv_bin,
            small_disk,
            logs,
            DISK_BYTES,
            'topics:=[velocity, odometry]',
            'types:=[std_msgs/msg/Float64, nav_msgs/msg/Odometry]',
            'flush_period_s:=0.05',
        ),
    )
    pub = procs.spawn(
        'publisher',
        publisher_cmd(
            '--rate', '1000', '--count', '0', '--topics', 'velocity,odometry', '--go-on-stdin'
        ),
    )
    procs.start_when_matched(rec, pub)
    path = only_file(small_disk / 'logs' if small_disk else logs)
    seen: list[float] = []
    deadline = time.monotonic() + 120
    while rec.poll() is None:  # what a streaming reader finds on disk, until the recorder stops
        seen = velocities(path) or seen
        assert time.monotonic() < deadline, 'the disk never filled'
        time.sleep(0.05)
    pub.send_signal(signal.SIGTERM)
    pub.wait(timeout=10)
    log = procs.log(rec)
    assert rec.returncode == ExitStatus.DISK_FULL, log
    assert 'Traceback' not in log
    failures = [line for line in log.splitlines() if line.startswith('recorder: disk full')]
    assert len(failures) == 1, log
    assert len(seen) > 100
    if 'the file is complete' in failures[0]:
        final = path
        assert check_structure(str(final)).problems == []
    else:
        assert '--recover' in failures[0]
        final = tmp_path / 'recovered.mcap'
        assert recover(str(path), str(final)).messages > 0
    with open(final, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        values = [m.data for _, _, _, m in reader.iter_decoded_messages(topics=[f'{NS}/velocity'])]
    # In order with no gap, and nothing lost that had reached a complete chunk on disk.
    assert values == [float(i) for i in range(len(values))]
    assert len(values) >= len(seen)


def test_recorder_refuses_a_full_disk_at_start(procs, small_disk, tmp_path, venv_bin):
    logs = tmp_path / 'logs'
    if small_disk is not None:  # leave less than one chunk free
        (small_disk / 'logs').mkdir()
        filler = small_disk / 'filler'
        with open(filler, 'wb') as f:
            try:
                f.write(bytes(DISK_BYTES))
            except OSError as error:
                assert error.errno == errno.ENOSPC
    # output_dir and a parent are made by the recorder, and removed again when it is refused
    made = (small_disk / 'logs' if small_disk else tmp_path) / 'new'
    # a later -p overrides the output_dir given first
    cmd = full_disk_recorder(venv_bin, small_disk, logs, 0, f'output_dir:={made / "logs"}')
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    assert result.returncode == ExitStatus.DISK_FULL, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('recorder: disk full at start'), lines
    assert 'ready:' not in result.stdout
    assert list((small_disk or tmp_path).rglob('*.mcap')) == []
    assert not made.exists()


def test_recover_onto_a_full_disk_exits_4_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    import parafoil_sim.recorder.mcap_file as mcap_file
    from parafoil_sim.recorder.recorder_node import main

    rec, cid = start(tmp_path / 'cut.mcap', limit=1 << 30)
    record_one = serialize_message(Float64(data=1.0))
    for i in range(50):
        rec.write(cid, 1000 + i, 1000 + i, record_one, i)
    rec.flush()  # cut after a flush: never closed
    monkeypatch.setattr(mcap_file, 'create_exclusive', full_after(300))
    out = tmp_path / 'out.mcap'
    assert main(['recorder', '--recover', str(tmp_path / 'cut.mcap'), str(out)]) == 4
    assert 'No space left' in capsys.readouterr().err
    assert not out.exists()
