"""The chunk writer: an MCAP file written the way rosbag2 writes one.

Header profile ``ros2``, schemas in ``ros2msg`` encoding, channels in ``cdr``, chunk
compression, and at the end a ``rosbag2`` metadata record; the texts of the rosbag2 metadata
(channel metadata, the bag's metadata YAML) come from :mod:`.rosbag2_metadata`. The writer
has no defaults of the recorder's settings (:mod:`.settings`): its callers pass them.
Nothing here imports rclpy.

Records are serialised with the ``mcap`` package's record classes, except the message record,
the one record written thousands of times a second: :meth:`McapRecording.write` packs it with
one ``struct`` call into the open chunk and notes its message index entry, about a fifth of
the cost of ``mcap.writer.Writer.add_message`` (which builds a dataclass, a record builder and
a per-message index object). The layout is the one that Writer produces: schemas and channels
inside the chunks that first need them, each chunk followed by its message indexes, then data
end (with the data section CRC), a summary that repeats schemas and channels, statistics,
chunk, attachment and metadata indexes, summary offsets (one per group that is there) and the
footer with its CRC. ``recorder --recover`` writes through the same class.

Every record reaches the file in one write of whole records, and a failed write (a full disk)
cuts the file back to the end of its last complete chunk: :class:`RecordingWriteError`.
"""

from dataclasses import dataclass
import errno
import os
import struct
from typing import Any, BinaryIO, Callable
import zlib

import lz4.frame
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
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
import zstandard

from .rosbag2_metadata import (
    bag_metadata_yaml,
    channel_metadata,
    MESSAGE_ENCODING,
    METADATA_KEY,
    METADATA_NAME,
    PROFILE,
    SCHEMA_ENCODING,
    TopicRecord,
)

COMPRESSIONS = {
    'zstd': CompressionType.ZSTD,
    'lz4': CompressionType.LZ4,
    'none': CompressionType.NONE,
}
# A metadata record right after the header: the distribution, readable from a cut file.
DISTRO_METADATA_NAME = 'parafoil_sim'
LIBRARY = 'parafoil_sim recorder'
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


class RecordingWriteError(OSError):
    """Writing the recording failed (``errno`` ENOSPC for a full disk); the file was cut back.

    The file then ends where its last complete chunk (with its message indexes) ends, so a
    streaming reader reads it up to there and ``recorder --recover`` completes it. The
    recording accepts no more messages; :meth:`McapRecording.close` still tries to write the
    summary. ``lost`` counts the messages of the chunk that could not be written.
    """

    def __init__(self, error: OSError, path: str, lost: int) -> None:
        super().__init__(error.errno, error.strerror or str(error), path)
        self.lost = lost


@dataclass
class _ChunkStats:
    """What the summary needs of one chunk on disk, and where its message indexes end."""

    index: ChunkIndex
    counts: dict[int, int]
    end: int


def create_exclusive(path: str) -> BinaryIO:
    """Open a new file for unbuffered writing; an existing file is never overwritten."""
    return open(path, 'xb', buffering=0)


class McapRecording:
    """One MCAP file being written: open exclusively, add schemas, channels and messages.

    The writer of the recorder and of ``recorder --recover``. Every byte goes to the file in
    whole records (a chunk and its message indexes in one write), so when a write fails (a
    full disk) the file is cut back to the end of the last complete chunk and stays a valid
    prefix (:class:`RecordingWriteError`). CRCs: each chunk's, the data section's (in the
    data end record) and the summary's (in the footer).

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
    library
        The header's library string.
    ros_distro
        The ROS 2 distribution that records, for the rosbag2 metadata record. When given, it
        is also written at once in a small metadata record named ``parafoil_sim`` after the
        header, so that a file cut before its end still says it (``--recover`` reads it).
    profile
        The header's profile (``ros2``: a ``rosbag2`` metadata record is written at close).
    open_file
        Opens ``path`` for writing; default :func:`create_exclusive` (tests pass one whose
        writes fail).

    """

    def __init__(
        self,
        path: str,
        *,
        compression: str,
        chunk_size: int,
        fsync: bool,
        library: str = LIBRARY,
        ros_distro: str = '',
        profile: str = PROFILE,
        open_file: Callable[[str], BinaryIO] | None = None,
    ) -> None:
        self._compression = _CHUNK_NAMES[compression_type(compression)]
        if self._compression == 'zstd':
            self._compress = zstandard.ZstdCompressor().compress
        elif self._compression == 'lz4':
            self._compress = lz4.frame.compress
        else:
            self._compress = bytes
        self.path = path
        self.ros_distro = ros_distro
        self._fsync = fsync
        self._profile = profile
        self._chunk_size = chunk_size
        self._schemas: dict[int, Schema] = {}
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[int, Channel] = {}
        self._topics: dict[int, TopicRecord] = {}
        self._chunks: list[_ChunkStats] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._count = 0
        self._position = 0
        self._data_crc = 0
        self._failed: RecordingWriteError | None = None
        self._closed = False
        self._new_chunk()
        self._file: BinaryIO = (open_file or create_exclusive)(path)
        try:
            head = MAGIC + _serialise(Header(profile=profile, library=library))
            if ros_distro:
                record = self._metadata_record(
                    DISTRO_METADATA_NAME, {'ros_distro': ros_distro, 'library': library}
                )
                self._metadata_indexes.append(
                    MetadataIndex(offset=len(head), length=len(record), name=DISTRO_METADATA_NAME)
                )
                head += record
            self._output(head)
            self._sync()
        except OSError:  # a full disk at start: no file is left behind
            self._file.close()
            os.unlink(path)
            raise

    @property
    def message_count(self) -> int:
        """Messages written so far (in the file, or in the chunk in progress)."""
        if self._failed is not None:
            return self._count
        return self._count + self._chunk_messages()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has finished the file."""
        return self._closed

    def topic_records(self) -> dict[int, TopicRecord]:
        """What the rosbag2 metadata says of each channel, with the counts in the file."""
        counts = self._channel_counts()
        for channel_id, topic in self._topics.items():
            topic.message_count = counts[channel_id]
        return dict(self._topics)

    def _channel_counts(self) -> dict[int, int]:
        counts = dict.fromkeys(self._channels, 0)
        for chunk in self._chunks:
            for channel_id, n in chunk.counts.items():
                counts[channel_id] += n
        return counts

    @property
    def failed(self) -> RecordingWriteError | None:
        """The write error that stopped the recording, if one did."""
        return self._failed

    def add_schema(
        self,
        type_name: str,
        definition: str,
        schema_id: int | None = None,
        encoding: str = SCHEMA_ENCODING,
    ) -> int:
        """Register a schema (``ros2msg`` by default) once per type and return its id.

        ``schema_id`` keeps a given id (``--recover`` keeps the cut file's ids).
        """
        if schema_id is None:
            known = self._schema_ids.get(type_name)
            if known is not None:
                return known
            schema_id = max(self._schemas, default=0) + 1
        elif schema_id in self._schemas:
            return schema_id
        schema = Schema(
            id=schema_id, name=type_name, encoding=encoding, data=definition.encode('utf-8')
        )
        self._schemas[schema_id] = schema
        self._schema_ids.setdefault(type_name, schema_id)
        self._chunk += _serialise(schema)
        return schema_id

    def add_channel(
        self,
        topic: str,
        type_name: str,
        definition: str,
        offered_qos_profiles: list[dict[str, Any]],
        type_hash: str,
        channel_id: int | None = None,
    ) -> int:
        """Register a ``cdr`` channel with rosbag2's channel metadata and return its id."""
        record = TopicRecord(topic, type_name, offered_qos_profiles, type_hash)
        return self.add_channel_record(
            topic,
            MESSAGE_ENCODING,
            self.add_schema(type_name, definition),
            channel_metadata(record),
            record,
            channel_id,
        )

    def add_channel_record(
        self,
        topic: str,
        message_encoding: str,
        schema_id: int,
        metadata: dict[str, str],
        topic_record: TopicRecord | None,
        channel_id: int | None = None,
    ) -> int:
        """Register a channel as given (schema id 0: no schema) and return its id.

        ``topic_record`` is what the rosbag2 metadata says of it (None: not listed there).
        """
        if channel_id is None:
            channel_id = max(self._channels, default=0) + 1
        elif channel_id in self._channels:
            return channel_id
        channel = Channel(
            id=channel_id,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata),
        )
        self._channels[channel_id] = channel
        self._chunk += _serialise(channel)
        if topic_record is not None:
            self._topics[channel_id] = topic_record
        self._index[channel_id] = []
        return channel_id

    def write(
        self, channel_id: int, log_time: int, publish_time: int, data: bytes, sequence: int = 0
    ) -> None:
        """Add one message (the serialized bytes as they arrived), times in ns.

        Raises
        ------
        RecordingWriteError
            When the chunk this message completes could not be written (after a full disk,
            messages are no longer accepted: the error is raised again).

        """
        if self._failed is not None:
            raise self._failed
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

    def add_metadata(self, name: str, metadata: dict[str, str]) -> None:
        """Write a metadata record now (between chunks), indexed in the summary."""
        self._outside_chunk(
            self._metadata_record(name, metadata),
            lambda start, length: self._metadata_indexes.append(
                MetadataIndex(offset=start, length=length, name=name)
            ),
        )

    def add_attachment(
        self, log_time: int, create_time: int, name: str, media_type: str, data: bytes
    ) -> None:
        """Write an attachment record now (between chunks), indexed in the summary."""
        record = _serialise(Attachment(create_time, log_time, name, media_type, data))
        self._outside_chunk(
            record,
            lambda start, length: self._attachment_indexes.append(
                AttachmentIndex(start, length, log_time, create_time, len(data), name, media_type)
            ),
        )

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the OS (and the disk, by fsync).

        Raises
        ------
        RecordingWriteError
            When writing or syncing failed; the file was cut back to its last complete chunk.

        """
        if self._closed or self._failed is not None:
            return
        self._close_chunk()
        try:
            self._sync()
        except OSError as error:
            # What reached the disk is then unknown: the file is kept as it is (a reader
            # stops at the first record that does not parse) and the recording stops.
            self._fail(error, 0)

    def close(self) -> bool:
        """Write the metadata record, the summary and the indexes; close the file.

        Returns whether the file was finished. After a write error (a full disk) it tries
        once to write the summary after the last complete chunk; if that fails too, the file
        is left cut after that chunk (readable by streaming, recoverable by ``--recover``).
        """
        if self._closed:
            return self._finished
        self._closed = True
        self._finished = False
        try:
            if self._failed is None:
                try:
                    self._close_chunk()
                except RecordingWriteError:
                    pass  # that chunk is lost; the summary of the rest is still worth trying
            try:
                self._output(self._finish())
                self._sync()
                self._finished = True
            except OSError as error:
                self._cut_back()
                if self._failed is None:
                    self._failed = RecordingWriteError(error, self.path, 0)
        finally:
            self._file.close()
        return self._finished

    def _metadata_record(self, name: str, metadata: dict[str, str]) -> bytes:
        return _serialise(Metadata(name=name, metadata=dict(metadata)))

    def _outside_chunk(self, record: bytes, index: Callable[[int, int], None]) -> None:
        if self._failed is not None:
            raise self._failed
        self._close_chunk()
        start = self._position
        try:
            self._output(record)
        except OSError as error:
            self._fail(error, 0)
        index(start, len(record))

    def _output(self, data: bytes) -> None:
        """Write all of ``data``; on an error, cut the file back to where it was."""
        view = memoryview(data)
        written = 0
        try:
            while written < len(view):
                n = self._file.write(view[written:])
                if n is None or n <= 0:
                    raise OSError(errno.EIO, 'write made no progress')
                written += n
        except OSError:
            self._cut_back()
            raise
        self._data_crc = zlib.crc32(view, self._data_crc)
        self._position += len(view)

    def _cut_back(self) -> None:
        try:
            self._file.truncate(self._position)
            self._file.seek(self._position)
        except OSError:
            pass  # nothing more can be done; --recover stops at the first bad record

    def _sync(self) -> None:
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    def _fail(self, error: OSError, lost: int) -> None:
        self._failed = RecordingWriteError(error, self.path, lost)
        raise self._failed

    def _new_chunk(self) -> None:
        self._chunk = bytearray()
        self._index: dict[int, list[int]] = {cid: [] for cid in self._channels}
        self._chunk_start = 2**64 - 1
        self._chunk_end = 0

    def _chunk_messages(self) -> int:
        return sum(len(entries) for entries in self._index.values()) // 2

    def _close_chunk(self) -> None:
        messages = self._chunk_messages()
        if messages == 0 or self._failed is not None:
            return  # schema and channel records wait for the chunk of their first message
        data = bytes(self._chunk)
        compressed = self._compress(data)
        start = self._position
        out = bytearray(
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
        chunk_length = len(out)
        offsets: dict[int, int] = {}
        counts: dict[int, int] = {}
        for channel_id, entries in self._index.items():
            if not entries:
                continue
            offsets[channel_id] = start + len(out)
            size = 8 * len(entries)
            out += _MESSAGE_INDEX.pack(Opcode.MESSAGE_INDEX, 6 + size, channel_id, size)
            out += struct.pack(f'<{len(entries)}Q', *entries)
            counts[channel_id] = len(entries) // 2
        try:
            self._output(out)
        except OSError as error:
            self._fail(error, messages)
        self._chunks.append(
            _ChunkStats(
                ChunkIndex(
                    message_start_time=self._chunk_start,
                    message_end_time=self._chunk_end,
                    chunk_start_offset=start,
                    chunk_length=chunk_length,
                    message_index_offsets=offsets,
                    message_index_length=len(out) - chunk_length,
                    compression=self._compression,
                    compressed_size=len(compressed),
                    uncompressed_size=len(data),
                ),
                counts,
                self._position,
            )
        )
        self._count += messages
        self._new_chunk()

    def _finish(self) -> bytes:
        """The records after the last chunk: metadata, data end, summary, footer, magic."""
        counts = self._channel_counts()
        start_ns = min((c.index.message_start_time for c in self._chunks), default=None)
        end_ns = max((c.index.message_end_time for c in self._chunks), default=0)
        out = bytearray()
        metadata_indexes = list(self._metadata_indexes)
        if self._profile == PROFILE:
            record = self._metadata_record(
                METADATA_NAME,
                {
                    METADATA_KEY: bag_metadata_yaml(
                        os.path.basename(self.path),
                        list(self.topic_records().values()),
                        start_ns,
                        end_ns,
                        self.ros_distro,
                    )
                },
            )
            metadata_indexes.append(
                MetadataIndex(offset=self._position, length=len(record), name=METADATA_NAME)
            )
            out += record
        data_crc = zlib.crc32(out, self._data_crc)
        out += _serialise(DataEnd(data_section_crc=data_crc))

        summary_start = self._position + len(out)
        summary = bytearray()
        offsets = []
        groups: list[tuple[int, list[McapRecord]]] = [
            (Opcode.SCHEMA, list(self._schemas.values())),
            (Opcode.CHANNEL, list(self._channels.values())),
            (
                Opcode.STATISTICS,
                [
                    Statistics(
                        attachment_count=len(self._attachment_indexes),
                        channel_count=len(self._channels),
                        channel_message_counts=counts,
                        chunk_count=len(self._chunks),
                        message_count=self._count,
                        message_end_time=end_ns,
                        message_start_time=start_ns or 0,
                        metadata_count=len(metadata_indexes),
                        schema_count=len(self._schemas),
                    )
                ],
            ),
            (Opcode.CHUNK_INDEX, [c.index for c in self._chunks]),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes),
            (Opcode.METADATA_INDEX, metadata_indexes),
        ]
        for opcode, records in groups:
            group_start = len(summary)
            for record in records:
                summary += _serialise(record)
            if records:  # a summary offset only for a group that is there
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
        out += summary
        out += _serialise(
            Footer(
                summary_start=summary_start,
                summary_offset_start=summary_offset_start,
                summary_crc=crc,
            )
        )
        out += MAGIC
        return bytes(out)


def _serialise(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()
