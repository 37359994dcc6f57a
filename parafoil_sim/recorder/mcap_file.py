"""An MCAP file written the way rosbag2 writes one, on top of the ``mcap`` package's Writer.

Header profile ``ros2``, schemas in ``ros2msg`` encoding, channels in ``cdr`` with the
``offered_qos_profiles`` and ``topic_type_hash`` metadata keys, chunk compression, and at the
end a ``rosbag2`` metadata record whose ``serialized_metadata`` is the bag's metadata YAML
(version 9). Nothing here imports rclpy.
"""

from dataclasses import dataclass, field
import os
from typing import Any, BinaryIO

from mcap.writer import CompressionType, Writer
import yaml

COMPRESSIONS = {
    'zstd': CompressionType.ZSTD,
    'lz4': CompressionType.LZ4,
    'none': CompressionType.NONE,
}
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
METADATA_NAME = 'rosbag2'
METADATA_KEY = 'serialized_metadata'
BAG_METADATA_VERSION = 9
LIBRARY = 'parafoil_sim recorder'
INFINITE_NS = 2**63 - 1


def compression_type(name: str) -> CompressionType:
    """Map a compression name (``zstd``, ``lz4``, ``none``) to the mcap Writer's enum.

    Raises
    ------
    ValueError
        For any other name; the message names the input and the choices.

    """
    try:
        return COMPRESSIONS[name]
    except KeyError:
        raise ValueError(
            f"unknown compression '{name}' (choose one of {', '.join(COMPRESSIONS)})"
        ) from None


def duration_dict(nanoseconds: int) -> dict[str, int]:
    """Return rosbag2's ``{sec, nsec}`` form of a duration in ns (infinite stays rmw's value)."""
    nanoseconds = min(max(int(nanoseconds), 0), INFINITE_NS)
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def qos_dict(
    history: str = 'keep_last',
    depth: int = 10,
    reliability: str = 'reliable',
    durability: str = 'volatile',
    deadline_ns: int = INFINITE_NS,
    lifespan_ns: int = INFINITE_NS,
    liveliness: str = 'automatic',
    liveliness_lease_duration_ns: int = INFINITE_NS,
    avoid_ros_namespace_conventions: bool = False,
) -> dict[str, Any]:
    """Return one QoS profile in rosbag2's YAML form (version 9: policies as short names)."""
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': duration_dict(deadline_ns),
        'lifespan': duration_dict(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': duration_dict(liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def dump_yaml(value: Any) -> str:
    """Dump in yaml-cpp's block style, keys in the given order."""
    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False)


@dataclass
class TopicRecord:
    """What the rosbag2 metadata says about one recorded topic."""

    name: str
    type: str
    offered_qos_profiles: list[dict[str, Any]]
    type_hash: str
    message_count: int = 0


@dataclass
class _Stats:
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0
    topics: dict[int, TopicRecord] = field(default_factory=dict)


def bag_metadata_yaml(
    file_name: str,
    topics: list[TopicRecord],
    start_ns: int | None,
    end_ns: int,
) -> str:
    """Return the ``serialized_metadata`` text: rosbag2's BagMetadata YAML for one MCAP file."""
    count = sum(t.message_count for t in topics)
    start = start_ns if start_ns is not None else 0
    duration = max(end_ns - start, 0) if start_ns is not None else 0
    metadata = {
        'version': BAG_METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {
                'topic_metadata': {
                    'name': t.name,
                    'type': t.type,
                    'serialization_format': MESSAGE_ENCODING,
                    'offered_qos_profiles': t.offered_qos_profiles,
                    'type_description_hash': t.type_hash,
                },
                'message_count': t.message_count,
            }
            for t in topics
        ],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [
            {
                'path': file_name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': duration},
                'message_count': count,
            }
        ],
        'custom_data': {},
        'ros_distro': os.environ.get('ROS_DISTRO', 'kilted'),
    }
    return dump_yaml(metadata)


class McapRecording:
    """One MCAP file being written: open exclusively, add schemas, channels and messages.

    Parameters
    ----------
    path
        File to create; an existing file is never overwritten (``FileExistsError``).
    compression
        ``zstd``, ``lz4`` or ``none``: chunk compression.
    chunk_size
        Uncompressed bytes after which a chunk is closed even between flushes.
    fsync
        Whether :meth:`flush` also asks the OS to put the data on the disk.

    """

    def __init__(
        self,
        path: str,
        compression: str = 'zstd',
        chunk_size: int = 1024 * 1024,
        fsync: bool = True,
        library: str = LIBRARY,
    ) -> None:
        kind = compression_type(compression)
        self.path = path
        self._fsync = fsync
        self._file: BinaryIO = open(path, 'xb')
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kind)
        self._writer.start(profile=PROFILE, library=library)
        self._schemas: dict[str, int] = {}
        self._stats = _Stats()
        self._closed = False

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._stats.count

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has finished the file."""
        return self._closed

    def add_schema(self, type_name: str, definition: str) -> int:
        """Register a ``ros2msg`` schema once per type and return its id."""
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING, data=definition.encode('utf-8')
            )
            self._schemas[type_name] = schema_id
        return schema_id

    def add_channel(
        self,
        topic: str,
        type_name: str,
        definition: str,
        offered_qos_profiles: list[dict[str, Any]],
        type_hash: str,
    ) -> int:
        """Register a ``cdr`` channel with rosbag2's channel metadata and return its id."""
        schema_id = self.add_schema(type_name, definition)
        channel_id = self._writer.register_channel(
            topic=topic,
            message_encoding=MESSAGE_ENCODING,
            schema_id=schema_id,
            metadata={
                'offered_qos_profiles': dump_yaml(offered_qos_profiles),
                'topic_type_hash': type_hash,
            },
        )
        self._stats.topics[channel_id] = TopicRecord(
            topic, type_name, offered_qos_profiles, type_hash
        )
        return channel_id

    def write(
        self, channel_id: int, log_time: int, publish_time: int, data: bytes, sequence: int = 0
    ) -> None:
        """Add one message (the serialized bytes as they arrived), times in ns."""
        self._writer.add_message(
            channel_id=channel_id,
            log_time=log_time,
            data=data,
            publish_time=publish_time,
            sequence=sequence & 0xFFFFFFFF,
        )
        stats = self._stats
        stats.count += 1
        stats.topics[channel_id].message_count += 1
        if stats.start_ns is None or log_time < stats.start_ns:
            stats.start_ns = log_time
        if log_time > stats.end_ns:
            stats.end_ns = log_time

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the OS (and the disk, by fsync)."""
        if self._closed:
            return
        self._writer.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and the indexes; close the file."""
        if self._closed:
            return
        self._closed = True
        try:
            stats = self._stats
            self._writer.flush()
            self._writer.add_metadata(
                METADATA_NAME,
                {
                    METADATA_KEY: bag_metadata_yaml(
                        os.path.basename(self.path),
                        list(stats.topics.values()),
                        stats.start_ns,
                        stats.end_ns,
                    )
                },
            )
            self._writer.finish()
            self._file.flush()
            if self._fsync:
                os.fsync(self._file.fileno())
        finally:
            self._file.close()
