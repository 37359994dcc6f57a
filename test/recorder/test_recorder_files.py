"""Recorder pieces that need no ROS graph: schema text, type hashes, the MCAP writer wrapper."""

import json
import os

from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from mcap_ros2._dynamic import generate_dynamic
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import serialize_message
from recording_helpers import add_typed_channel
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_types_from_msg
from std_msgs.msg import Float64
import yaml

from parafoil_sim import message_definitions
from parafoil_sim.recorder import mcap_file, rosbag2_metadata
from parafoil_sim.recorder.mcap_file import McapRecording
from parafoil_sim.recorder.rosbag2_metadata import qos_dict

DELIMITER = '=' * 80


def installed_msg(package: str, name: str) -> str:
    path = os.path.join(get_package_share_directory(package), 'msg', name + '.msg')
    with open(path, encoding='utf-8') as f:
        return f.read()


def split_definition(text: str) -> tuple[str, list[tuple[str, str]]]:
    parts = text.split('\n' + DELIMITER + '\n')
    nested = []
    for part in parts[1:]:
        first, _, body = part.partition('\n')
        assert first.startswith('MSG: ')
        nested.append((first[len('MSG: ') :], body))
    return parts[0], nested


def test_odometry_definition_is_rosbag2_form_from_installed_files():
    text = message_definitions.message_definition('nav_msgs/msg/Odometry')
    root, nested = split_definition(text)
    assert root == installed_msg('nav_msgs', 'Odometry')
    names = [name for name, _ in nested]
    # Every nested type once, spelled as the field spells it (never pkg/msg/Type).
    assert len(names) == len(set(names))
    assert all('/msg/' not in name for name in names)
    assert set(names) == {
        'std_msgs/Header',
        'builtin_interfaces/Time',
        'geometry_msgs/PoseWithCovariance',
        'geometry_msgs/Pose',
        'geometry_msgs/Point',
        'geometry_msgs/Quaternion',
        'geometry_msgs/TwistWithCovariance',
        'geometry_msgs/Twist',
        'geometry_msgs/Vector3',
    }
    for name, body in nested:
        package, type_name = name.split('/')
        assert body == installed_msg(package, type_name), name
    # Depth first: Header is followed by the Time it uses.
    assert names.index('builtin_interfaces/Time') == names.index('std_msgs/Header') + 1


NESTED = {  # the telemetry types of issue 9: nested types of other packages, arrays of them
    'sensor_msgs/msg/Imu': {'std_msgs/Header', 'geometry_msgs/Quaternion'},
    'sensor_msgs/msg/NavSatFix': {'sensor_msgs/NavSatStatus', 'builtin_interfaces/Time'},
    'sensor_msgs/msg/FluidPressure': {'std_msgs/Header'},
    'geometry_msgs/msg/WrenchStamped': {'geometry_msgs/Wrench', 'geometry_msgs/Vector3'},
    'diagnostic_msgs/msg/DiagnosticArray': {
        'diagnostic_msgs/DiagnosticStatus',
        'diagnostic_msgs/KeyValue',
    },
}


@pytest.mark.parametrize(
    'type_name',
    ['nav_msgs/msg/Odometry', 'std_msgs/msg/Float64', 'std_msgs/msg/String', *NESTED],
)
def test_definitions_parse_in_mcap_ros2_and_rosbags(type_name):
    text = message_definitions.message_definition(type_name)
    assert type_name in generate_dynamic(type_name, text)
    assert type_name in get_types_from_msg(text, type_name)
    _, nested = split_definition(text)
    names = [name for name, _ in nested]
    assert set(names) >= NESTED.get(type_name, set())
    assert len(names) == len(set(names))
    for name, body in nested:  # each nested text is the installed file
        assert body == installed_msg(*name.split('/')), name


def test_flat_type_has_no_nested_section():
    assert message_definitions.message_definition('std_msgs/msg/Float64') == installed_msg(
        'std_msgs', 'Float64'
    )


def test_type_hash_comes_from_installed_description():
    path = os.path.join(get_package_share_directory('std_msgs'), 'msg', 'String.json')
    with open(path, encoding='utf-8') as f:
        expected = json.load(f)['type_hashes'][0]['hash_string']
    assert message_definitions.type_hash('std_msgs/msg/String') == expected
    assert expected.startswith('RIHS01_')


@pytest.mark.parametrize(
    ('type_name', 'fragment'),
    [
        ('nonexistent_msgs/msg/Thing', 'nonexistent_msgs'),
        ('std_msgs/msg/NoSuchType', 'NoSuchType'),
        ('not a type', 'not a type'),
    ],
)
def test_unknown_type_is_named_in_the_error(type_name, fragment):
    with pytest.raises(message_definitions.UnknownMessageType, match=fragment):
        message_definitions.message_definition(type_name)
    with pytest.raises(message_definitions.UnknownMessageType, match=fragment):
        message_definitions.message_class(type_name)


def test_field_types_ignores_comments_constants_and_primitives():
    text = (
        '# geometry_msgs/Point not a field\n'
        'uint8 MODE=1  # constant\n'
        'string<=10 short\n'
        'float64[36] covariance\n'
        'Point[] points\n'
        'std_msgs/Header header\n'
    )
    assert message_definitions.field_types(text, 'geometry_msgs') == {
        'geometry_msgs/Point',
        'std_msgs/Header',
    }


def test_compression_names():
    assert set(mcap_file.COMPRESSIONS) == {'zstd', 'lz4', 'none'}
    with pytest.raises(ValueError, match="'brotli'"):
        mcap_file.compression_type('brotli')


def test_qos_yaml_is_what_rosbags_reads():
    profiles = [qos_dict(durability='transient_local', depth=1)]
    parsed = parse_qos(rosbag2_metadata.dump_yaml(profiles))
    assert len(parsed) == 1
    assert parsed[0].durability.name == 'TRANSIENT_LOCAL'
    assert parsed[0].reliability.name == 'RELIABLE'
    assert parsed[0].depth == 1
    assert profiles[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}


def write_sample(path, compression='zstd', count=50):
    rec = McapRecording(str(path), compression=compression, chunk_size=1 << 20, fsync=False)
    cid = add_typed_channel(rec, '/velocity', 'std_msgs/msg/Float64')
    oid = add_typed_channel(rec, '/odometry', 'nav_msgs/msg/Odometry')
    for i in range(count):
        rec.write(cid, 1000 + i, 900 + i, serialize_message(Float64(data=float(i))), i)
        odom = Odometry()
        odom.pose.pose.position.x = float(i)
        rec.write(oid, 1000 + i, 900 + i, serialize_message(odom), i)
        if i % 10 == 9:
            rec.flush()
    return rec


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_recording_reads_back_with_embedded_schemas(tmp_path, compression):
    path = tmp_path / 'a.mcap'
    write_sample(path, compression).close()
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 100
        assert {c.compression for c in summary.chunk_indexes} == {
            '' if compression == 'none' else compression
        }
        channels = {c.topic: c for c in summary.channels.values()}
        assert channels['/velocity'].message_encoding == 'cdr'
        assert channels['/velocity'].metadata['topic_type_hash'].startswith('RIHS01_')
        assert yaml.safe_load(channels['/odometry'].metadata['offered_qos_profiles'])[0][
            'reliability'
        ] == ('reliable')
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas['nav_msgs/msg/Odometry'].encoding == 'ros2msg'
        velocity = [
            (m.log_time, m.publish_time, d.data)
            for _, _, m, d in reader.iter_decoded_messages(topics=['/velocity'])
        ]
        assert velocity == [(1000 + i, 900 + i, float(i)) for i in range(50)]
        odometry = [
            d.pose.pose.position.x
            for _, _, _, d in reader.iter_decoded_messages(topics=['/odometry'])
        ]
        assert odometry == [float(i) for i in range(50)]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert bag['version'] == 9
    assert bag['storage_identifier'] == 'mcap'
    assert bag['message_count'] == 100
    assert bag['relative_file_paths'] == ['a.mcap']
    assert {
        t['topic_metadata']['name']: t['message_count'] for t in bag['topics_with_message_count']
    } == {
        '/velocity': 50,
        '/odometry': 50,
    }
    assert bag['duration']['nanoseconds'] == 49
    assert bag['starting_time']['nanoseconds_since_epoch'] == 1000


def test_existing_file_is_never_overwritten(tmp_path):
    path = tmp_path / 'keep.mcap'
    path.write_bytes(b'precious')
    with pytest.raises(FileExistsError):
        McapRecording(str(path), compression='zstd', chunk_size=1 << 20, fsync=False)
    assert path.read_bytes() == b'precious'


def test_new_recording_path_does_not_collide(tmp_path):
    from datetime import datetime, timezone

    from parafoil_sim.recorder.recorder_node import new_recording_path

    now = datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone.utc)
    first = new_recording_path(str(tmp_path), 'parafoil', now)
    assert os.path.basename(first) == 'parafoil_20260102T030405Z.mcap'
    open(first, 'w').close()
    second = new_recording_path(str(tmp_path), 'parafoil', now)
    assert second != first and not os.path.exists(second)


def test_same_records_as_the_mcap_writer(tmp_path):
    """The fast message path lays the file out exactly as mcap's own Writer does."""
    from mcap.records import SummaryOffset
    from mcap.stream_reader import StreamReader
    from mcap.writer import Writer

    ours, theirs = tmp_path / 'ours.mcap', tmp_path / 'theirs.mcap'
    definition = message_definitions.message_definition('nav_msgs/msg/Odometry')
    rec = McapRecording(str(ours), compression='zstd', chunk_size=1 << 20, fsync=False)
    with open(theirs, 'wb') as stream:
        writer = Writer(stream, enable_data_crcs=True)
        writer.start(rosbag2_metadata.PROFILE, mcap_file.LIBRARY)
        channel = rec.add_channel('/odom', 'nav_msgs/msg/Odometry', definition, [qos_dict()], 'h')
        schema_id = writer.register_schema('nav_msgs/msg/Odometry', 'ros2msg', definition.encode())
        their_channel = writer.register_channel(
            '/odom',
            'cdr',
            schema_id,
            {
                'offered_qos_profiles': rosbag2_metadata.dump_yaml([qos_dict()]),
                'topic_type_hash': 'h',
            },
        )
        for i in range(700):
            odom = Odometry()
            odom.pose.pose.position.x = float(i)
            data = serialize_message(odom)
            rec.write(channel, 10 * i + 7, 10 * i + 3, data, i)
            writer.add_message(their_channel, 10 * i + 7, data, 10 * i + 3, i)
            if i % 250 == 249:
                rec.flush()
                writer.flush()
        rec.close()
        with open(ours, 'rb') as f:
            metadata = next(make_reader(f).iter_metadata())
        writer.flush()
        writer.add_metadata('rosbag2', dict(metadata.metadata))
        writer.finish()

    def records(path):
        # mcap's Writer also points at its empty attachment index group; nothing else differs
        return [
            r
            for r in StreamReader(str(path), emit_chunks=True, validate_crcs=True).records
            if not (isinstance(r, SummaryOffset) and r.group_length == 0)
        ]

    mine, reference = records(ours), records(theirs)
    assert len(mine) == len(reference)
    assert mine[:-1] == reference[:-1]  # the footers differ only in their summary offsets
