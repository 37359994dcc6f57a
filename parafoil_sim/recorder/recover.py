"""Rewrite an MCAP file cut short (SIGKILL, power loss) as a complete, indexed one.

The input is read record by record from the start, so no summary or index is needed: every
schema, channel and message found in complete chunks is copied, and the readable front of a
chunk cut in the middle is salvaged too. Reading stops at the data end record, at the cut, or at
the first record that does not parse (a power loss can leave zeros or garbage at the end). The
output is written by the recorder's own writer (:class:`.mcap_file.McapRecording`) with the same
profile, chunk compression and ids; for the ``ros2`` profile a fresh ``rosbag2`` metadata record
describes what was recovered. Nothing here imports rclpy.
"""

from dataclasses import dataclass, field
import errno
from io import BytesIO
import os
import struct
import sys
from typing import BinaryIO, Iterator
import zlib

import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Chunk, Header, Message, Metadata, Schema
import zstandard

from ..cli import ExitStatus
from . import settings
from .mcap_file import COMPRESSIONS, DISTRO_METADATA_NAME, MAGIC, McapRecording
from .rosbag2_metadata import bag_ros_distro, METADATA_NAME, topic_record_from_channel, TopicRecord

_KNOWN_OPCODES = {int(op) for op in Opcode}


class RecoveryError(ValueError):
    """The input is not an MCAP file, or the output exists already."""


@dataclass
class RecoveryReport:
    """What :func:`recover` found and wrote."""

    messages: int = 0
    channels: int = 0
    schemas: int = 0
    chunks: int = 0
    salvaged: int = 0
    skipped: int = 0
    finished_input: bool = False
    stopped_at: int = 0
    reason: str = ''
    topics: dict[int, TopicRecord] = field(default_factory=dict)
    ros_distro: str = ''


@dataclass
class _Raw:
    opcode: int
    offset: int
    content: bytes
    complete: bool


def _records(stream: BinaryIO, size: int) -> Iterator[_Raw]:
    while True:
        offset = stream.tell()
        head = stream.read(9)
        if len(head) < 9:
            if head:
                yield _Raw(-1, offset, head, False)
            return
        opcode, length = struct.unpack('<BQ', head)
        if opcode not in _KNOWN_OPCODES and opcode < 0x80:
            yield _Raw(opcode, offset, b'', False)
            return
        available = size - offset - 9
        content = stream.read(min(length, max(available, 0)))
        yield _Raw(opcode, offset, content, len(content) == length)
        if len(content) < length:
            return


def _inner_records(data: bytes) -> Iterator[Schema | Channel | Message]:
    """Parse the records of (the readable front of) a chunk's uncompressed data."""
    position = 0
    while position + 9 <= len(data):
        opcode, length = struct.unpack_from('<BQ', data, position)
        start, end = position + 9, position + 9 + length
        if end > len(data):
            return
        stream = ReadDataStream(BytesIO(data[start:end]))
        if opcode == Opcode.SCHEMA:
            yield Schema.read(stream)
        elif opcode == Opcode.CHANNEL:
            yield Channel.read(stream)
        elif opcode == Opcode.MESSAGE:
            yield Message.read(stream, length)
        position = end


def _chunk_data(chunk: Chunk) -> bytes:
    if chunk.compression == 'zstd':
        data = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
    elif chunk.compression == 'lz4':
        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == '':
        data = chunk.data
    else:
        raise McapError(f"unknown chunk compression '{chunk.compression}'")
    if len(data) != chunk.uncompressed_size:
        raise McapError('chunk size does not match its header')
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise McapError('chunk CRC does not match its data')
    return data


def _partial_chunk_data(content: bytes) -> bytes:
    """Decompress what there is of a chunk cut in the middle of its data."""
    fixed = 8 + 8 + 8 + 4
    if len(content) < fixed + 4:
        return b''
    (name_length,) = struct.unpack_from('<I', content, fixed)
    data_start = fixed + 4 + name_length + 8
    if len(content) <= data_start:
        return b''
    compression = content[fixed + 4 : fixed + 4 + name_length].decode('utf-8', 'replace')
    data = content[data_start:]
    try:
        if compression == 'zstd':
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
        if compression == 'lz4':
            return lz4.frame.LZ4FrameDecompressor().decompress(data)
    except (zstandard.ZstdError, RuntimeError):
        return b''
    return data if compression == '' else b''


class _Copier:
    """Copies schemas, channels and messages into the recording, keeping their ids."""

    def __init__(self, recording: McapRecording, report: RecoveryReport) -> None:
        self.recording = recording
        self.report = report
        self.schema_names: dict[int, str] = {}
        self.channels: set[int] = set()

    def copy(self, record: Schema | Channel | Message, salvaged: bool = False) -> None:
        if isinstance(record, Schema):
            if record.id not in self.schema_names:
                self.recording.add_schema(
                    record.name,
                    record.data.decode('utf-8', 'surrogateescape'),
                    schema_id=record.id,
                    encoding=record.encoding,
                )
                self.schema_names[record.id] = record.name
                self.report.schemas += 1
        elif isinstance(record, Channel):
            if record.id not in self.channels:
                schema_id = record.schema_id if record.schema_id in self.schema_names else 0
                self.recording.add_channel_record(
                    record.topic,
                    record.message_encoding,
                    schema_id,
                    dict(record.metadata),
                    topic_record_from_channel(
                        record.topic,
                        self.schema_names.get(record.schema_id, ''),
                        record.metadata,
                    ),
                    channel_id=record.id,
                )
                self.channels.add(record.id)
                self.report.channels += 1
        else:
            if record.channel_id not in self.channels:
                self.report.skipped += 1
                return
            self.recording.write(
                record.channel_id,
                record.log_time,
                record.publish_time,
                record.data,
                record.sequence,
            )
            self.report.messages += 1
            self.report.salvaged += int(salvaged)


@dataclass
class _Front:
    """What the front of the input says before its first chunk."""

    header: Header
    compression: str = settings.COMPRESSION.default  # no chunk: the recorder's default
    ros_distro: str = ''


def _read_front(stream: BinaryIO, size: int, in_path: str) -> _Front:
    """The header, the first chunk's compression and the distribution record, if there."""
    stream.seek(len(MAGIC))
    front: _Front | None = None
    for raw in _records(stream, size):
        if not raw.complete:
            break
        if front is None:
            if raw.opcode != Opcode.HEADER:
                break
            front = _Front(Header.read(ReadDataStream(BytesIO(raw.content))))
            continue
        if raw.opcode == Opcode.METADATA:
            try:
                metadata = Metadata.read(ReadDataStream(BytesIO(raw.content)))
            except (McapError, struct.error, ValueError):
                break
            if metadata.name == DISTRO_METADATA_NAME:
                front.ros_distro = metadata.metadata.get('ros_distro', '')
        elif raw.opcode == Opcode.CHUNK:
            if len(raw.content) >= 32:
                (length,) = struct.unpack_from('<I', raw.content, 28)
                name = raw.content[32 : 32 + length].decode('utf-8', 'replace') or 'none'
                front.compression = name if name in COMPRESSIONS else front.compression
            break
        elif raw.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            break
    if front is None:
        raise RecoveryError(f"input '{in_path}' has no readable MCAP header")
    stream.seek(len(MAGIC))
    return front


def recover(in_path: str, out_path: str) -> RecoveryReport:
    """Copy everything readable of ``in_path`` into a new, finished MCAP file ``out_path``.

    The output is written by :class:`McapRecording`, the recorder's own writer, with the
    input's profile, chunk compression and schema and channel ids, and for the ``ros2`` profile
    a fresh ``rosbag2`` metadata record with the distribution the input names (its
    ``parafoil_sim`` record, written right after the header, or its ``rosbag2`` record).

    Raises
    ------
    RecoveryError
        If the input is missing or not MCAP, or the output exists (it is never overwritten).

    """
    if not os.path.isfile(in_path):
        raise RecoveryError(f"input '{in_path}' does not exist or is not a file")
    if os.path.lexists(out_path):
        raise RecoveryError(f"output '{out_path}' exists already; it is never overwritten")
    size = os.path.getsize(in_path)
    with open(in_path, 'rb') as stream:
        if stream.read(len(MAGIC)) != MAGIC:
            raise RecoveryError(f"input '{in_path}' is not an MCAP file (no MCAP magic)")
        front = _read_front(stream, size, in_path)
        report = RecoveryReport()
        recording = McapRecording(
            out_path,
            compression=front.compression,
            chunk_size=settings.CHUNK_SIZE_BYTES.default,
            fsync=True,
            library=f'{front.header.library} (recovered)'.strip(),
            ros_distro=front.ros_distro,
            profile=front.header.profile,
        )
        try:
            _copy_all(stream, size, recording, report)
            if not recording.close():
                raise recording.failed or OSError(f"could not finish '{out_path}'")
        except BaseException:
            recording.close()
            os.unlink(out_path)
            raise
    report.topics = recording.topic_records()
    report.ros_distro = recording.ros_distro
    return report


def _copy_all(
    stream: BinaryIO, size: int, recording: McapRecording, report: RecoveryReport
) -> None:
    copier = _Copier(recording, report)
    report.reason = f'no data end record; it ends at byte {size}'
    for raw in _records(stream, size):
        report.stopped_at = raw.offset
        if raw.opcode == Opcode.HEADER and raw.complete:
            continue  # the recording wrote it from the front read first
        if not raw.complete:
            if raw.opcode == Opcode.CHUNK:
                for record in _inner_records(_partial_chunk_data(raw.content)):
                    copier.copy(record, salvaged=True)
            report.reason = f'cut inside a record at byte {raw.offset}'
            break
        if raw.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            report.finished_input = True
            report.reason = 'data end record'
            break
        try:
            _copy_record(raw, copier, recording)
        except (McapError, zstandard.ZstdError, RuntimeError, struct.error, ValueError) as error:
            report.reason = f'unreadable record at byte {raw.offset}: {error}'
            break


def _copy_record(raw: _Raw, copier: _Copier, recording: McapRecording) -> None:
    stream = ReadDataStream(BytesIO(raw.content))
    if raw.opcode == Opcode.CHUNK:
        chunk = Chunk.read(stream)
        records = list(_inner_records(_chunk_data(chunk)))
        copier.report.chunks += 1
        for record in records:
            copier.copy(record)
    elif raw.opcode == Opcode.SCHEMA:
        copier.copy(Schema.read(stream))
    elif raw.opcode == Opcode.CHANNEL:
        copier.copy(Channel.read(stream))
    elif raw.opcode == Opcode.MESSAGE:
        copier.copy(Message.read(stream, len(raw.content)))
    elif raw.opcode == Opcode.METADATA:
        metadata = Metadata.read(stream)
        if metadata.name == METADATA_NAME:  # a fresh one is written; keep its distribution
            if not recording.ros_distro:
                recording.ros_distro = bag_ros_distro(metadata.metadata)
        elif metadata.name != DISTRO_METADATA_NAME:  # that one the recording wrote already
            recording.add_metadata(metadata.name, dict(metadata.metadata))
    elif raw.opcode == Opcode.ATTACHMENT:
        attachment = Attachment.read(stream)
        recording.add_attachment(
            attachment.log_time,
            attachment.create_time,
            attachment.name,
            attachment.media_type,
            attachment.data,
        )


def recover_main(in_path: str, out_path: str) -> int:
    """Command line entry of ``recorder --recover IN OUT``; returns the exit status.

    2 for a missing or non-MCAP input or an existing output, 4 when the output's disk is full
    (nothing is left of the output then), 0 when recovered.
    """
    try:
        report = recover(in_path, out_path)
    except (RecoveryError, OSError) as error:
        print(f'recorder --recover: {error}', file=sys.stderr)
        if isinstance(error, OSError) and error.errno in (errno.ENOSPC, errno.EDQUOT):
            return ExitStatus.DISK_FULL
        return ExitStatus.BAD_INPUT
    state = 'finished' if report.finished_input else f'cut short ({report.reason})'
    print(
        f'recovered {report.messages} messages ({report.salvaged} from a cut chunk) on '
        f'{report.channels} channels from {report.chunks} chunks of {in_path}, which was '
        f'{state}, into {out_path}'
    )
    return 0
