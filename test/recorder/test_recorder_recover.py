"""`recorder --recover`: a file cut anywhere becomes a complete one with what reached the disk."""

import os
from pathlib import Path
import shutil

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_structure import check as check_structure
import pytest
from rclpy.serialization import serialize_message
from recording_helpers import add_typed_channel
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64
import yaml

from parafoil_sim.recorder.mcap_file import McapRecording
from parafoil_sim.recorder.recorder_node import main
from parafoil_sim.recorder.recover import recover, RecoveryError

FLUSH_EVERY = 10


def start(path, compression='zstd'):
    rec = McapRecording(str(path), compression=compression, chunk_size=1 << 20, fsync=False)
    cid = add_typed_channel(rec, '/velocity', 'std_msgs/msg/Float64')
    return rec, cid


def write(rec, cid, first, last):
    for i in range(first, last):
        rec.write(cid, 10_000 + i, 5_000 + i, serialize_message(Float64(data=float(i))), i)
        if (i + 1) % FLUSH_EVERY == 0:
            rec.flush()


def velocities(path):
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, 'no summary: file not finished'
        values = [d.data for _, _, _, d in reader.iter_decoded_messages()]
        assert bool(summary.chunk_indexes) == bool(values), 'chunk index missing'
        assert summary.statistics.message_count == len(values)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert bag['message_count'] == len(values)
    return values


def killed_copy(tmp_path, compression='zstd', flushed=45, unflushed=7):
    """A file as SIGKILL leaves it: what the last flush handed to the OS, no summary."""
    rec, cid = start(tmp_path / 'live.mcap', compression)
    write(rec, cid, 0, flushed)
    write(rec, cid, flushed, flushed + unflushed)
    cut = tmp_path / 'cut.mcap'
    shutil.copyfile(tmp_path / 'live.mcap', cut)
    rec.close()
    return cut


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_killed_file_recovers_every_flushed_message(tmp_path, compression):
    cut = killed_copy(tmp_path, compression, flushed=45, unflushed=3)
    with open(cut, 'rb') as f:
        with pytest.raises(Exception):  # noqa: B017 - a cut file has no footer: readers refuse
            make_reader(f).get_summary()
    out = tmp_path / 'fixed.mcap'
    report = recover(str(cut), str(out))
    # Flushed after 10, 20, 30, 40: everything up to 39 reached the file; 40..47 did not.
    assert velocities(out) == [float(i) for i in range(40)]
    assert report.messages == 40
    assert not report.finished_input
    with AnyReader([Path(out)]) as reader:
        assert [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()] == [
            float(i) for i in range(40)
        ]


def test_cut_anywhere_gives_a_prefix(tmp_path):
    rec, cid = start(tmp_path / 'whole.mcap', 'zstd')
    write(rec, cid, 0, 60)
    rec.close()
    data = (tmp_path / 'whole.mcap').read_bytes()
    header_end = 8 + 9 + int.from_bytes(data[9:17], 'little')
    previous = 0
    for n, size in enumerate(range(header_end, len(data), max(1, len(data) // 97))):
        cut = tmp_path / f'cut{n}.mcap'
        cut.write_bytes(data[:size])
        out = tmp_path / f'out{n}.mcap'
        recover(str(cut), str(out))
        values = velocities(out)
        assert values == [float(i) for i in range(len(values))], size
        assert len(values) >= previous, size
        previous = len(values)
    assert previous == 60
    (tmp_path / 'header_only.mcap').write_bytes(data[: header_end - 1])
    with pytest.raises(RecoveryError, match='header'):
        recover(str(tmp_path / 'header_only.mcap'), str(tmp_path / 'never.mcap'))
    assert not (tmp_path / 'never.mcap').exists()


def test_front_of_a_cut_chunk_is_salvaged(tmp_path):
    rec, cid = start(tmp_path / 'whole.mcap', 'none')
    write(rec, cid, 0, 30)
    rec.close()
    data = (tmp_path / 'whole.mcap').read_bytes()
    with open(tmp_path / 'whole.mcap', 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    last = chunks[-1]
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[: last.chunk_start_offset + last.chunk_length // 2])
    report = recover(str(cut), str(tmp_path / 'out.mcap'))
    values = velocities(tmp_path / 'out.mcap')
    assert 20 < len(values) < 30
    assert values == [float(i) for i in range(len(values))]
    assert report.salvaged == len(values) - 20


def test_zeros_after_a_power_loss_are_ignored(tmp_path):
    cut = killed_copy(tmp_path, flushed=30, unflushed=0)
    with open(cut, 'ab') as f:
        f.write(bytes(4096))
    report = recover(str(cut), str(tmp_path / 'out.mcap'))
    assert velocities(tmp_path / 'out.mcap') == [float(i) for i in range(30)]
    assert 'byte' in report.reason


def test_finished_file_recovers_whole(tmp_path):
    rec, cid = start(tmp_path / 'whole.mcap')
    write(rec, cid, 0, 25)
    rec.close()
    report = recover(str(tmp_path / 'whole.mcap'), str(tmp_path / 'again.mcap'))
    assert report.finished_input
    assert velocities(tmp_path / 'again.mcap') == [float(i) for i in range(25)]


def test_output_is_never_overwritten(tmp_path):
    cut = killed_copy(tmp_path)
    out = tmp_path / 'exists.mcap'
    out.write_bytes(b'keep me')
    with pytest.raises(RecoveryError, match='exists'):
        recover(str(cut), str(out))
    assert out.read_bytes() == b'keep me'
    assert main(['recorder', '--recover', str(cut), str(out)]) == 2
    assert out.read_bytes() == b'keep me'


def test_not_mcap_input_is_refused_and_nothing_written(tmp_path, capsys):
    bad = tmp_path / 'notes.txt'
    bad.write_text('not a recording')
    out = tmp_path / 'out.mcap'
    assert main(['recorder', '--recover', str(bad), str(out)]) == 2
    assert 'notes.txt' in capsys.readouterr().err
    assert not out.exists()
    assert main(['recorder', '--recover', str(tmp_path / 'missing.mcap'), str(out)]) == 2
    assert not out.exists()


def test_cli_recovers(tmp_path, capsys):
    cut = killed_copy(tmp_path, flushed=20, unflushed=5)
    out = tmp_path / 'cli.mcap'
    assert main(['recorder', '--recover', str(cut), str(out)]) == 0
    assert 'recovered 20 messages' in capsys.readouterr().out
    assert velocities(out) == [float(i) for i in range(20)]
    assert os.path.getsize(out) > 0


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_recovered_and_normal_files_pass_the_structural_check(tmp_path, compression):
    cut = killed_copy(tmp_path, compression, flushed=45, unflushed=3)
    assert check_structure(str(tmp_path / 'live.mcap')).problems == []  # the normal file
    out = tmp_path / 'fixed.mcap'
    recover(str(cut), str(out))
    structure = check_structure(str(out))
    assert structure.problems == []
    assert structure.messages == 40


def test_the_structural_check_finds_what_mcap_doctor_found(tmp_path):
    """mcap's Writer (which --recover used) points a summary offset at a missing group."""
    from mcap.writer import Writer

    path = tmp_path / 'writer.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start('ros2', 'test')
        schema = writer.register_schema('std_msgs/msg/Float64', 'ros2msg', b'float64 data\n')
        channel = writer.register_channel('/velocity', 'cdr', schema)
        writer.add_message(channel, 1, serialize_message(Float64(data=1.0)), 1)
        writer.finish()
    problems = check_structure(str(path)).problems
    assert any('points at no group' in p and '0xa' in p for p in problems), problems


def test_the_structural_check_finds_a_flipped_bit(tmp_path):
    rec, cid = start(tmp_path / 'whole.mcap', 'none')
    write(rec, cid, 0, 30)
    rec.close()
    data = bytearray((tmp_path / 'whole.mcap').read_bytes())
    with open(tmp_path / 'whole.mcap', 'rb') as f:
        chunk = make_reader(f).get_summary().chunk_indexes[1]
    data[chunk.chunk_start_offset + chunk.chunk_length - 3] ^= 0x10  # inside a message
    (tmp_path / 'flipped.mcap').write_bytes(data)
    problems = check_structure(str(tmp_path / 'flipped.mcap')).problems
    assert any('CRC' in p for p in problems), problems


def test_recover_keeps_the_distribution_ids_metadata_and_attachments(tmp_path):
    rec = McapRecording(
        str(tmp_path / 'live.mcap'),
        compression='zstd',
        chunk_size=1 << 20,
        fsync=False,
        ros_distro='kilted',
    )
    cid = add_typed_channel(rec, '/velocity', 'std_msgs/msg/Float64', channel_id=7)
    rec.add_attachment(5, 6, 'notes.txt', 'text/plain', b'drop 1')
    rec.add_metadata('test_rig', {'site': 'range 3'})
    write(rec, cid, 0, 20)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes((tmp_path / 'live.mcap').read_bytes())  # no summary, no rosbag2 record
    rec.close()
    out = tmp_path / 'out.mcap'
    report = recover(str(cut), str(out))
    assert report.ros_distro == 'kilted'
    assert check_structure(str(out)).problems == []
    with open(out, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert set(summary.channels) == {7}
        assert reader.get_header().library == 'parafoil_sim recorder (recovered)'
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = [(a.name, a.data) for a in reader.iter_attachments()]
    assert yaml.safe_load(metadata['rosbag2']['serialized_metadata'])['ros_distro'] == 'kilted'
    assert metadata['test_rig'] == {'site': 'range 3'}
    assert metadata['parafoil_sim']['ros_distro'] == 'kilted'
    assert attachments == [('notes.txt', b'drop 1')]
