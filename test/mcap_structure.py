"""A structural check of an MCAP file, written from the MCAP specification (format version 0).

Independent of the package's writer and of the ``mcap`` package: plain ``struct`` parsing of
the records as the specification lays them out (https://mcap.dev/spec), the checks that
``mcap doctor`` makes on the layout. :func:`problems` returns what is wrong, one sentence each;
an empty list is a file that passes:

- magic at both ends; a header first; records that parse and fill their stated lengths;
- the data section: every chunk's uncompressed size and CRC, records inside chunks only
  schemas, channels and messages, each message's channel (and each channel's schema) defined
  before it, message times inside the chunk's start and end times; each chunk's message
  indexes (right after it) point at messages of their channel with their log times, and list
  every message of the chunk once; attachment CRCs; the data end record's data section CRC
  (of every byte before it, magic included; 0 means not computed);
- the footer: summary start right after the data end record; the summary CRC;
- every summary offset points at a non-empty group of records of its opcode, inside the
  summary, that fills its length exactly; every group of the summary has one;
- every chunk index points at its chunk (offset, length, times, sizes, compression) and at its
  message indexes; every chunk has one; metadata and attachment indexes point at their
  records; the statistics count what the data section holds; the summary's schemas and
  channels include those of the data section, unchanged.
"""

from dataclasses import dataclass, field
import struct
import zlib

import lz4.frame
import zstandard

MAGIC = b'\x89MCAP0\r\n'
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX = range(9, 14)
SUMMARY_OFFSET, DATA_END = 14, 15
SUMMARY_OPCODES = {SCHEMA, CHANNEL, CHUNK_INDEX, ATTACHMENT_INDEX, STATISTICS, METADATA_INDEX}


class _Fields:
    """Reads the fields of one record's content, in order."""

    def __init__(self, data: bytes) -> None:
        self.data, self.at = data, 0

    def take(self, fmt: str) -> int:
        (value,) = struct.unpack_from('<' + fmt, self.data, self.at)
        self.at += struct.calcsize(fmt)
        return value

    def raw(self, n: int) -> bytes:
        if self.at + n > len(self.data):
            raise struct.error('field runs past the record')
        value = self.data[self.at : self.at + n]
        self.at += n
        return value

    def string(self) -> str:
        return self.raw(self.take('I')).decode('utf-8')

    def string_map(self) -> dict[str, str]:
        end = self.take('I') + self.at
        result = {}
        while self.at < end:
            key = self.string()
            result[key] = self.string()
        return result

    def done(self) -> bool:
        return self.at == len(self.data)


@dataclass
class _Record:
    opcode: int
    offset: int
    length: int  # whole record: 9 + content
    content: bytes


def _records(data: bytes, start: int, end: int) -> list[_Record]:
    out, at = [], start
    while at < end:
        if at + 9 > end:
            raise ValueError(f'record header cut at {at}')
        opcode, length = struct.unpack_from('<BQ', data, at)
        if at + 9 + length > end:
            raise ValueError(f'record at {at} (opcode {opcode:#x}) runs past {end}')
        out.append(_Record(opcode, at, 9 + length, data[at + 9 : at + 9 + length]))
        at += 9 + length
    return out


@dataclass
class Structure:
    """What a file holds, as the check found it."""

    problems: list[str] = field(default_factory=list)
    chunks: int = 0
    messages: int = 0
    channel_counts: dict[int, int] = field(default_factory=dict)
    summary_groups: dict[int, int] = field(default_factory=dict)  # opcode -> records


def check(path: str) -> Structure:
    """Check the file at ``path``; see the module docstring for what is checked."""
    with open(path, 'rb') as f:
        data = f.read()
    result = Structure()
    bad = result.problems.append
    if not data.startswith(MAGIC) or not data.endswith(MAGIC) or len(data) < 2 * 8 + 9 + 20:
        bad('no MCAP magic at the start or the end')
        return result
    footer_at = len(data) - 8 - 9 - 20
    opcode, length = struct.unpack_from('<BQ', data, footer_at)
    if opcode != FOOTER or length != 20:
        bad('no footer record before the closing magic')
        return result
    summary_start, summary_offset_start, summary_crc = struct.unpack_from(
        '<QQI', data, footer_at + 9
    )
    data_end = summary_start or summary_offset_start or footer_at
    try:
        records = _records(data, 8, data_end)
    except ValueError as error:
        bad(f'data section: {error}')
        return result
    if not records or records[0].opcode != HEADER:
        bad('the first record is not a header')
    if not records or records[-1].opcode != DATA_END:
        bad('the data section does not end with a data end record')
    else:
        (data_crc,) = struct.unpack_from('<I', records[-1].content)
        computed = zlib.crc32(data[: records[-1].offset])
        if data_crc not in (0, computed):
            bad(f'data section CRC {data_crc:#x} != {computed:#x}')
    if summary_start and summary_start != records[-1].offset + records[-1].length:
        bad('summary start is not right after the data end record')
    if summary_crc:
        computed = zlib.crc32(data[summary_start or summary_offset_start : footer_at + 9 + 16])
        if summary_crc != computed:
            bad(f'summary CRC {summary_crc:#x} != {computed:#x}')

    schemas: dict[int, bytes] = {}
    channels: dict[int, bytes] = {}
    by_offset = {r.offset: r for r in records}
    chunk_info: dict[int, tuple] = {}  # offset -> (start, end, compression, csize, usize, ...)
    index_offsets: dict[int, dict[int, int]] = {}
    metadata_at: dict[int, str] = {}
    attachments_at: dict[int, str] = {}
    start_time, end_time = None, None

    def define(record: _Record, where: str) -> None:
        fields = _Fields(record.content)
        if record.opcode == SCHEMA:
            schema_id = fields.take('H')
            fields.string(), fields.string(), fields.raw(fields.take('I'))
            if schemas.get(schema_id, record.content) != record.content:
                bad(f'{where}: schema {schema_id} defined twice, differently')
            schemas[schema_id] = record.content
        else:
            channel_id, schema_id = fields.take('H'), fields.take('H')
            fields.string(), fields.string(), fields.string_map()
            if schema_id and schema_id not in schemas:
                bad(f'{where}: channel {channel_id} uses schema {schema_id}, not defined before')
            if channels.get(channel_id, record.content) != record.content:
                bad(f'{where}: channel {channel_id} defined twice, differently')
            channels[channel_id] = record.content
        if not fields.done():
            bad(f'{where}: record longer than its fields')

    i = 1
    while i < len(records) - 1:
        record = records[i]
        where = f'record at {record.offset}'
        try:
            if record.opcode in (SCHEMA, CHANNEL):
                define(record, where)
            elif record.opcode == MESSAGE:
                bad(f'{where}: a message outside a chunk (this writer chunks every message)')
            elif record.opcode == CHUNK:
                i = _check_chunk(records, i, define, channels, result, chunk_info, index_offsets)
                start, end = chunk_info[record.offset][:2]
                start_time = start if start_time is None else min(start_time, start)
                end_time = end if end_time is None else max(end_time, end)
                continue
            elif record.opcode == MESSAGE_INDEX:
                bad(f'{where}: a message index not right after a chunk')
            elif record.opcode == METADATA:
                fields = _Fields(record.content)
                metadata_at[record.offset] = fields.string()
                fields.string_map()
            elif record.opcode == ATTACHMENT:
                fields = _Fields(record.content)
                fields.take('Q'), fields.take('Q')
                name = fields.string()
                fields.string(), fields.raw(fields.take('Q'))
                crc_at = fields.at
                crc = fields.take('I')
                if crc and crc != zlib.crc32(record.content[:crc_at]):
                    bad(f'{where}: attachment CRC does not match')
                attachments_at[record.offset] = name
            elif record.opcode in (HEADER, FOOTER, DATA_END) or record.opcode in SUMMARY_OPCODES:
                if record.opcode not in (SCHEMA, CHANNEL):
                    bad(f'{where}: opcode {record.opcode:#x} inside the data section')
        except (struct.error, UnicodeDecodeError, KeyError) as error:
            bad(f'{where}: does not parse: {error}')
        i += 1

    if summary_start or summary_offset_start:
        _check_summary(
            data,
            summary_start,
            summary_offset_start,
            footer_at,
            by_offset,
            schemas,
            channels,
            chunk_info,
            index_offsets,
            metadata_at,
            attachments_at,
            (start_time, end_time),
            result,
        )
    return result


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        return lz4.frame.decompress(data)
    raise ValueError(f"unknown compression '{compression}'")


def _check_chunk(records, i, define, channels, result, chunk_info, index_offsets) -> int:
    """Check the chunk at ``records[i]`` and the message indexes after it; return the next i."""
    bad = result.problems.append
    record = records[i]
    where = f'chunk at {record.offset}'
    fields = _Fields(record.content)
    start, end, size, crc = fields.take('Q'), fields.take('Q'), fields.take('Q'), fields.take('I')
    compression = fields.string()
    compressed = fields.raw(fields.take('Q'))
    if not fields.done():
        bad(f'{where}: record longer than its fields')
    inner = _decompress(compression, compressed, size)
    if len(inner) != size:
        bad(f'{where}: {len(inner)} bytes uncompressed, header says {size}')
    if crc and zlib.crc32(inner) != crc:
        bad(f'{where}: CRC of the uncompressed data does not match')
    messages: dict[int, tuple[int, int]] = {}  # offset in chunk -> (channel, log time)
    for inner_record in _records(inner, 0, len(inner)):
        inner_where = f'{where}, record at {inner_record.offset} inside'
        if inner_record.opcode in (SCHEMA, CHANNEL):
            define(inner_record, inner_where)
        elif inner_record.opcode == MESSAGE:
            m = _Fields(inner_record.content)
            channel_id, _, log_time = m.take('H'), m.take('I'), m.take('Q')
            if channel_id not in channels:
                bad(f'{inner_where}: message on channel {channel_id}, not defined before')
            messages[inner_record.offset] = (channel_id, log_time)
            if not start <= log_time <= end:
                bad(f'{inner_where}: log time outside the chunk times')
        else:
            bad(f'{inner_where}: opcode {inner_record.opcode:#x} not allowed in a chunk')
    channel_ids = {c for c, _ in messages.values()}
    result.chunks += 1
    result.messages += len(messages)
    for channel_id, _ in messages.values():
        result.channel_counts[channel_id] = result.channel_counts.get(channel_id, 0) + 1
    if messages and (
        min(t for _, t in messages.values()) != start
        or max(t for _, t in messages.values()) != end
    ):
        bad(f'{where}: start/end times are not those of its messages')
    # the message indexes that follow
    j, indexed, offsets = i + 1, {}, {}
    while j < len(records) and records[j].opcode == MESSAGE_INDEX:
        index = _Fields(records[j].content)
        channel_id = index.take('H')
        raw = index.raw(index.take('I'))
        if not index.done() or len(raw) % 16:
            bad(f'message index at {records[j].offset}: bad length')
        offsets[channel_id] = records[j].offset
        for log_time, offset in struct.iter_unpack('<QQ', raw):
            if messages.get(offset) != (channel_id, log_time):
                bad(
                    f'message index at {records[j].offset}: entry ({log_time}, {offset}) is not '
                    f'a message of channel {channel_id} at that time'
                )
            indexed[offset] = indexed.get(offset, 0) + 1
        j += 1
    if offsets and (
        set(offsets) != channel_ids
        or set(indexed) != set(messages)
        or any(n != 1 for n in indexed.values())
    ):
        bad(f'{where}: its message indexes do not list every message once')
    index_end = records[j - 1].offset + records[j - 1].length if j > i + 1 else None
    chunk_info[record.offset] = (
        start,
        end,
        compression,
        len(compressed),
        size,
        record.length,
        (index_end - record.offset - record.length) if index_end else 0,
    )
    index_offsets[record.offset] = offsets
    return j


def _check_summary(
    data,
    summary_start,
    offset_start,
    footer_at,
    by_offset,
    schemas,
    channels,
    chunk_info,
    index_offsets,
    metadata_at,
    attachments_at,
    times,
    result,
) -> None:
    bad = result.problems.append
    summary_end = offset_start or footer_at
    try:
        summary = _records(data, summary_start, summary_end) if summary_start else []
        offsets = _records(data, offset_start, footer_at) if offset_start else []
    except ValueError as error:
        bad(f'summary: {error}')
        return
    # groups: runs of records of one opcode
    groups: list[tuple[int, int, int]] = []  # opcode, start, length
    for record in summary:
        if record.opcode not in SUMMARY_OPCODES:
            bad(f'summary record at {record.offset}: opcode {record.opcode:#x} not allowed')
        if groups and groups[-1][0] == record.opcode:
            opcode, start, length = groups[-1]
            groups[-1] = (opcode, start, length + record.length)
        else:
            groups.append((record.opcode, record.offset, record.length))
        result.summary_groups[record.opcode] = result.summary_groups.get(record.opcode, 0) + 1
    pointed = set()
    for record in offsets:
        if record.opcode != SUMMARY_OFFSET:
            bad(f'summary offset section holds opcode {record.opcode:#x}')
            continue
        opcode, start, length = struct.unpack('<BQQ', record.content)
        if (opcode, start, length) not in groups:
            bad(
                f'summary offset for opcode {opcode:#x} at {start} (length {length}) points at '
                'no group of that opcode'
            )
        pointed.add((opcode, start, length))
    for group in groups:
        if group not in pointed:
            bad(f'summary group of opcode {group[0]:#x} at {group[1]} has no summary offset')

    summary_schemas, summary_channels, chunk_indexes = {}, {}, {}
    statistics = None
    for record in summary:
        fields = _Fields(record.content)
        try:
            if record.opcode == SCHEMA:
                summary_schemas[fields.take('H')] = record.content
            elif record.opcode == CHANNEL:
                summary_channels[fields.take('H')] = record.content
            elif record.opcode == CHUNK_INDEX:
                start, end, offset, length = (fields.take('Q') for _ in range(4))
                index_map_end = fields.take('I') + fields.at
                index_map = {}
                while fields.at < index_map_end:
                    channel_id = fields.take('H')
                    index_map[channel_id] = fields.take('Q')
                index_length = fields.take('Q')
                compression = fields.string()
                compressed, size = fields.take('Q'), fields.take('Q')
                chunk_indexes[offset] = index_map
                info = chunk_info.get(offset)
                if info is None:
                    bad(f'chunk index points at {offset}, where no chunk starts')
                elif info != (start, end, compression, compressed, size, length, index_length):
                    bad(f'chunk index of the chunk at {offset} does not describe it')
                elif index_map != index_offsets[offset]:
                    bad(f'chunk index of the chunk at {offset}: message index offsets are wrong')
            elif record.opcode in (METADATA_INDEX, ATTACHMENT_INDEX):
                offset, length = fields.take('Q'), fields.take('Q')
                if record.opcode == ATTACHMENT_INDEX:
                    fields.take('Q'), fields.take('Q'), fields.take('Q')
                name = fields.string()
                target = by_offset.get(offset)
                wanted = METADATA if record.opcode == METADATA_INDEX else ATTACHMENT
                names = metadata_at if wanted == METADATA else attachments_at
                if target is None or target.opcode != wanted or target.length != length:
                    bad(f'index record at {record.offset} points at no record of its kind')
                elif names.get(offset) != name:
                    bad(f'index record at {record.offset} names {name!r}, the record does not')
            elif record.opcode == STATISTICS:
                statistics = record.content
        except (struct.error, UnicodeDecodeError) as error:
            bad(f'summary record at {record.offset} does not parse: {error}')
    if set(chunk_indexes) != set(chunk_info):
        bad(f'{len(chunk_info)} chunks in the data section, {len(chunk_indexes)} chunk indexes')
    if any(summary_schemas.get(k) != v for k, v in schemas.items()):
        bad('a schema of the data section is missing from the summary, or differs there')
    if any(summary_channels.get(k) != v for k, v in channels.items()):
        bad('a channel of the data section is missing from the summary, or differs there')
    if statistics is not None:
        fields = _Fields(statistics)
        count, n_schemas = fields.take('Q'), fields.take('H')
        n_channels, n_attachments, n_metadata, n_chunks = (fields.take('I') for _ in range(4))
        start, end = fields.take('Q'), fields.take('Q')
        end_map = fields.take('I') + fields.at
        counts = {}
        while fields.at < end_map:
            channel_id = fields.take('H')
            counts[channel_id] = fields.take('Q')
        expected = (
            result.messages,
            len(schemas),
            len(channels),
            len(attachments_at),
            len(metadata_at),
            result.chunks,
        )
        if (count, n_schemas, n_channels, n_attachments, n_metadata, n_chunks) != expected:
            found = (count, n_schemas, n_channels, n_attachments, n_metadata, n_chunks)
            bad(f'statistics counts {found} != the data section {expected}')
        if {k: v for k, v in counts.items() if v} != result.channel_counts:
            bad('statistics: per-channel message counts do not match the data section')
        if result.messages and (start, end) != times:
            bad('statistics: message start/end times do not match the chunks')
