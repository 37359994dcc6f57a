"""Rewrite an MCAP file cut short (SIGKILL, power loss) as a complete, indexed one.

The input is read record by record from the start, so no summary or index is needed: every
schema, channel and message found in complete chunks is copied, and the readable front of a
chunk cut in the middle is salvaged too. Reading stops at the data end record, at the cut, or at
the first record that does not parse (a power loss can leave zeros or garbage at the end). The
output is written with the same profile and chunk compression; for the ``ros2`` profile a fresh
``rosbag2`` metadata record describes what was recovered. Nothing here imports rclpy.
"""

from dataclasses import dataclass, field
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
from mcap.writer import CompressionType, Writer
import yaml
import zstandard

from .mcap_file import (
    bag_metadata_yaml,
    COMPRESSIONS,
    METADATA_KEY,
    METADATA_NAME,
    PROFILE,
    TopicRecord,
)

MAGIC = b'\x89MCAP0\r\n'
EXIT_BAD_INPUT = 2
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
    def __init__(self, writer: Writer, report: RecoveryReport) -> None:
        self.writer = writer
        self.report = report
        self.schemas: dict[int, int] = {}
        self.schema_names: dict[int, str] = {}
        self.channels: dict[int, int] = {}
        self.start_ns: int | None = None
        self.end_ns = 0

    def copy(self, record: Schema | Channel | Message, salvaged: bool = False) -> None:
        if isinstance(record, Schema):
            if record.id not in self.schemas:
                self.schemas[record.id] = self.writer.register_schema(
                    record.name, record.encoding, record.data
                )
                self.schema_names[record.id] = record.name
                self.report.schemas += 1
        elif isinstance(record, Channel):
            if record.id not in self.channels:
                new_id = self.writer.register_channel(
                    record.topic,
                    record.message_encoding,
                    self.schemas.get(record.schema_id, 0),
                    dict(record.metadata),
                )
                self.channels[record.id] = new_id
                self.report.channels += 1
                self.report.topics[new_id] = _topic_record(
                    record, self.schema_names.get(record.schema_id, '')
                )
        else:
            channel_id = self.channels.get(record.channel_id)
            if channel_id is None:
                self.report.skipped += 1
                return
            self.writer.add_message(
                channel_id, record.log_time, record.data, record.publish_time, record.sequence
            )
            self.report.messages += 1
            self.report.salvaged += int(salvaged)
            self.report.topics[channel_id].message_count += 1
            if self.start_ns is None or record.log_time < self.start_ns:
                self.start_ns = record.log_time
            self.end_ns = max(self.end_ns, record.log_time)


def _topic_record(channel: Channel, type_name: str) -> TopicRecord:
    try:
        profiles = yaml.safe_load(channel.metadata.get('offered_qos_profiles', '')) or []
    except yaml.YAMLError:
        profiles = []
    return TopicRecord(
        channel.topic,
        type_name,
        profiles if isinstance(profiles, list) else [],
        channel.metadata.get('topic_type_hash', ''),
    )


def _first_compression(path: str) -> CompressionType:
    with open(path, 'rb') as stream:
        stream.read(len(MAGIC))
        for raw in _records(stream, os.path.getsize(path)):
            if raw.opcode == Opcode.CHUNK and len(raw.content) >= 32:
                (length,) = struct.unpack_from('<I', raw.content, 28)
                name = raw.content[32 : 32 + length].decode('utf-8', 'replace')
                return COMPRESSIONS.get(name or 'none', CompressionType.ZSTD)
            if raw.opcode in (Opcode.DATA_END, Opcode.FOOTER) or not raw.complete:
                break
    return CompressionType.ZSTD


def recover(in_path: str, out_path: str) -> RecoveryReport:
    """Copy everything readable of ``in_path`` into a new, finished MCAP file ``out_path``.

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
        report = RecoveryReport()
        out = open(out_path, 'xb')
        try:
            writer = Writer(out, compression=_first_compression(in_path))
            _copy_all(stream, size, writer, report, in_path, os.path.basename(out_path))
            out.flush()
            os.fsync(out.fileno())
            out.close()
        except BaseException:
            out.close()
            os.unlink(out_path)
            raise
    return report


def _copy_all(
    stream: BinaryIO,
    size: int,
    writer: Writer,
    report: RecoveryReport,
    in_path: str,
    out_name: str,
) -> None:
    copier = _Copier(writer, report)
    profile = ''
    started = False
    report.reason = f'no data end record; it ends at byte {size}'
    for raw in _records(stream, size):
        report.stopped_at = raw.offset
        if raw.opcode == Opcode.HEADER and raw.complete:
            header = Header.read(ReadDataStream(BytesIO(raw.content)))
            profile = header.profile
            writer.start(profile=profile, library=f'{header.library} (recovered)'.strip())
            started = True
            continue
        if not started:
            raise RecoveryError(f"input '{in_path}' has no readable MCAP header")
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
            _copy_record(raw, copier, writer)
        except (McapError, zstandard.ZstdError, RuntimeError, struct.error, ValueError) as error:
            report.reason = f'unreadable record at byte {raw.offset}: {error}'
            break
    if not started:
        raise RecoveryError(f"input '{in_path}' has no readable MCAP header")
    if profile == PROFILE:
        writer.add_metadata(
            METADATA_NAME,
            {
                METADATA_KEY: bag_metadata_yaml(
                    out_name,
                    list(report.topics.values()),
                    copier.start_ns,
                    copier.end_ns,
                    ros_distro='',  # not known after a cut: the metadata record is lost
                )
            },
        )
    writer.finish()


def _copy_record(raw: _Raw, copier: _Copier, writer: Writer) -> None:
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
        if metadata.name != METADATA_NAME:
            writer.add_metadata(metadata.name, dict(metadata.metadata))
    elif raw.opcode == Opcode.ATTACHMENT:
        attachment = Attachment.read(stream)
        writer.add_attachment(
            attachment.create_time,
            attachment.log_time,
            attachment.name,
            attachment.media_type,
            attachment.data,
        )


def recover_main(in_path: str, out_path: str) -> int:
    """Command line entry of ``recorder --recover IN OUT``; returns the exit status."""
    try:
        report = recover(in_path, out_path)
    except (RecoveryError, OSError) as error:
        print(f'recorder --recover: {error}', file=sys.stderr)
        return EXIT_BAD_INPUT
    state = 'finished' if report.finished_input else f'cut short ({report.reason})'
    print(
        f'recovered {report.messages} messages ({report.salvaged} from a cut chunk) on '
        f'{report.channels} channels from {report.chunks} chunks of {in_path}, which was '
        f'{state}, into {out_path}'
    )
    return 0
