"""An MCAP file written the way rosbag2 writes one.

Header profile ``ros2``, schemas in ``ros2msg`` encoding, channels in ``cdr`` with the
``offered_qos_profiles`` and ``topic_type_hash`` metadata keys, chunk compression, and at the
end a ``rosbag2`` metadata record whose ``serialized_metadata`` is the bag's metadata YAML
(version 9). Nothing here imports rclpy.

Records are serialised with the ``mcap`` package's record classes, except the message record,
the one record written thousands of times a second: :meth:`McapRecording.write` packs it with
one ``struct`` call into the open chunk and notes its message index entry, about a fifth of
the cost of ``mcap.writer.Writer.add_message`` (which builds a dataclass, a record builder and
a per-message index object). The layout is the one that Writer produces: schemas and channels
inside the chunks that first need them, each chunk followed by its message indexes, then data
end, a summary that repeats schemas and channels, statistics, chunk and metadata indexes,
summary offsets and the footer with its CRC.
"""

from dataclasses import dataclass
import os
import struct
from typing import Any, BinaryIO
import zlib

import lz4.frame
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import CompressionType
import yaml
import zstandard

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
MAGIC = b'\x89MCAP0\r\n'
# opcode, record length, then the message record: channel id, sequence, log and publish time
_MESSAGE = struct.Struct('<BQHIQQ')
_MESSAGE_FIXED = _MESSAGE.size - 9
_MESSAGE_INDEX = struct.Struct('<BQHI')
_CHUNK_NAMES = {CompressionType.ZSTD: 'zstd', CompressionType.LZ4: 'lz4', CompressionType.NONE: ''}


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


def bag_metadata_yaml(
    file_name: str,
    topics: list[TopicRecord],
    start_ns: int | None,
    end_ns: int,
    ros_distro: str,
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
        'ros_distro': ros_distro,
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
    ros_distro
        The ROS 2 distribution that records, for the rosbag2 metadata record.

    """

    def __init__(
        self,
        path: str,
        compression: str = 'zstd',
        chunk_size: int = 1024 * 1024,
        fsync: bool = True,
        library: str = LIBRARY,
        ros_distro: str = '',
    ) -> None:
        self._compression = _CHUNK_NAMES[compression_type(compression)]
        if self._compression == 'zstd':
            self._compress = zstandard.ZstdCompressor().compress
        elif self._compression == 'lz4':
            self._compress = lz4.frame.compress
        else:
            self._compress = bytes
        self.path = path
        self._fsync = fsync
        self._ros_distro = ros_distro
        self._chunk_size = chunk_size
        self._file: BinaryIO = open(path, 'xb')
        self._position = 0
        self._output(MAGIC)
        self._output(_serialise(Header(profile=PROFILE, library=library)))
        self._schemas: dict[str, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._topics: dict[int, TopicRecord] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._count = 0
        self._new_chunk()
        self._closed = False

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._count + self._chunk_messages()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has finished the file."""
        return self._closed

    def add_schema(self, type_name: str, definition: str) -> int:
        """Register a ``ros2msg`` schema once per type and return its id."""
        schema = self._schemas.get(type_name)
        if schema is None:
            schema = Schema(
                id=len(self._schemas) + 1,
                name=type_name,
                encoding=SCHEMA_ENCODING,
                data=definition.encode('utf-8'),
            )
            self._schemas[type_name] = schema
            self._chunk += _serialise(schema)
        return schema.id

    def add_channel(
        self,
        topic: str,
        type_name: str,
        definition: str,
        offered_qos_profiles: list[dict[str, Any]],
        type_hash: str,
    ) -> int:
        """Register a ``cdr`` channel with rosbag2's channel metadata and return its id."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=MESSAGE_ENCODING,
            schema_id=self.add_schema(type_name, definition),
            metadata={
                'offered_qos_profiles': dump_yaml(offered_qos_profiles),
                'topic_type_hash': type_hash,
            },
        )
        self._channels[channel.id] = channel
        self._chunk += _serialise(channel)
        self._topics[channel.id] = TopicRecord(topic, type_name, offered_qos_profiles, type_hash)
        self._counts[channel.id] = 0
        self._index[channel.id] = []
        return channel.id

    def write(
        self, channel_id: int, log_time: int, publish_time: int, data: bytes, sequence: int = 0
    ) -> None:
        """Add one message (the serialized bytes as they arrived), times in ns."""
        chunk = self._chunk
        index = self._index[channel_id]
        index.append(log_time)
        index.append(len(chunk))
        chunk += _MESSAGE.pack(
            Opcode.MESSAGE,
            _MESSAGE_FIXED + len(data),
            channel_id,
            sequence & 0xFFFFFFFF,
            log_time,
            publish_time,
        )
        chunk += data
        if log_time < self._chunk_start:
            self._chunk_start = log_time
        if log_time > self._chunk_end:
            self._chunk_end = log_time
        if len(chunk) >= self._chunk_size:
            self._close_chunk()

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the OS (and the disk, by fsync)."""
        if self._closed:
            return
        self._close_chunk()
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and the indexes; close the file."""
        if self._closed:
            return
        self._closed = True
        try:
            self._close_chunk()
            self._finish()
            self._file.flush()
            if self._fsync:
                os.fsync(self._file.fileno())
        finally:
            self._file.close()

    def _output(self, data: bytes) -> None:
        self._file.write(data)
        self._position += len(data)

    def _new_chunk(self, pending: bytes = b'') -> None:
        self._chunk = bytearray(pending)
        self._index: dict[int, list[int]] = {cid: [] for cid in self._channels}
        self._chunk_start = 2**64 - 1
        self._chunk_end = 0

    def _chunk_messages(self) -> int:
        return sum(len(entries) for entries in self._index.values()) // 2

    def _close_chunk(self) -> None:
        messages = self._chunk_messages()
        if messages == 0:
            return  # schema and channel records wait for the chunk of their first message
        data = bytes(self._chunk)
        compressed = self._compress(data)
        start = self._position
        self._output(
            _serialise(
                Chunk(
                    compression=self._compression,
                    data=compressed,
                    message_start_time=self._chunk_start,
                    message_end_time=self._chunk_end,
                    uncompressed_crc=zlib.crc32(data),
                    uncompressed_size=len(data),
                )
            )
        )
        chunk_length = self._position - start
        index_start = self._position
        offsets: dict[int, int] = {}
        for channel_id, entries in self._index.items():
            if not entries:
                continue
            offsets[channel_id] = self._position
            size = 8 * len(entries)
            self._output(
                _MESSAGE_INDEX.pack(Opcode.MESSAGE_INDEX, 6 + size, channel_id, size)
                + struct.pack(f'<{len(entries)}Q', *entries)
            )
            self._counts[channel_id] += len(entries) // 2
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=self._chunk_start,
                message_end_time=self._chunk_end,
                chunk_start_offset=start,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=self._position - index_start,
                compression=self._compression,
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        self._count += messages
        if self._start_ns is None or self._chunk_start < self._start_ns:
            self._start_ns = self._chunk_start
        self._end_ns = max(self._end_ns, self._chunk_end)
        self._new_chunk()

    def _finish(self) -> None:
        for channel_id, topic in self._topics.items():
            topic.message_count = self._counts[channel_id]
        metadata = Metadata(
            name=METADATA_NAME,
            metadata={
                METADATA_KEY: bag_metadata_yaml(
                    os.path.basename(self.path),
                    list(self._topics.values()),
                    self._start_ns,
                    self._end_ns,
                    self._ros_distro,
                )
            },
        )
        start = self._position
        self._output(_serialise(metadata))
        self._metadata_indexes.append(
            MetadataIndex(offset=start, length=self._position - start, name=METADATA_NAME)
        )
        self._output(_serialise(DataEnd(data_section_crc=0)))

        summary_start = self._position
        summary = bytearray()
        offsets = []
        groups: list[tuple[int, list[McapRecord]]] = [
            (Opcode.SCHEMA, list(self._schemas.values())),
            (Opcode.CHANNEL, list(self._channels.values())),
            (
                Opcode.STATISTICS,
                [
                    Statistics(
                        attachment_count=0,
                        channel_count=len(self._channels),
                        channel_message_counts=dict(self._counts),
                        chunk_count=len(self._chunk_indexes),
                        message_count=self._count,
                        message_end_time=self._end_ns,
                        message_start_time=self._start_ns or 0,
                        metadata_count=len(self._metadata_indexes),
                        schema_count=len(self._schemas),
                    )
                ],
            ),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        for opcode, records in groups:
            group_start = len(summary)
            for record in records:
                summary += _serialise(record)
            if records:
                offsets.append(
                    SummaryOffset(
                        group_opcode=opcode,
                        group_start=summary_start + group_start,
                        group_length=len(summary) - group_start,
                    )
                )
        summary_offset_start = summary_start + len(summary)
        for offset in offsets:
            summary += _serialise(offset)
        footer_head = struct.pack(
            '<BQQQ', Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start
        )
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._output(bytes(summary))
        self._output(
            _serialise(
                Footer(
                    summary_start=summary_start,
                    summary_offset_start=summary_offset_start,
                    summary_crc=crc,
                )
            )
        )
        self._output(MAGIC)


def _serialise(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()
