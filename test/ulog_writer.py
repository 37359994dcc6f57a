"""Test helper: a minimal PX4 ULog writer, from the format's specification (ULog version 1).

Written from https://docs.px4.io/main/en/dev_log/ulog_file_format.html, sharing no code with
any reader (the package reads ULogs with pyulog): the 16-byte file header (magic, version,
start timestamp in microseconds), a flag-bits message, one format message per topic
(``name:type field;type field;...``, fields packed in order without padding), then one
add-logged-message per topic and its data messages. Every message is ``uint16 size,
uint8 type`` followed by ``size`` bytes, little-endian.
"""

from pathlib import Path
import struct
from typing import Sequence

MAGIC = b'ULog\x01\x12\x35'
VERSION = 1
_TYPES = {
    'uint64_t': 'Q',
    'int64_t': 'q',
    'uint32_t': 'I',
    'int32_t': 'i',
    'uint16_t': 'H',
    'int16_t': 'h',
    'uint8_t': 'B',
    'int8_t': 'b',
    'float': 'f',
    'double': 'd',
    'bool': '?',
}


def _message(kind: str, payload: bytes) -> bytes:
    return struct.pack('<HB', len(payload), ord(kind)) + payload


class Topic:
    """One topic: its fields ``(type, name)`` (``float[4] q`` is an array of four)."""

    def __init__(self, name: str, fields: Sequence[tuple[str, str]]) -> None:
        self.name, self.fields = name, list(fields)
        self.packing = '<'
        for kind, _ in self.fields:
            if '[' in kind:
                base, count = kind[:-1].split('[')
                self.packing += _TYPES[base] * int(count)
            else:
                self.packing += _TYPES[kind]
        self.rows: list[tuple] = []

    def format(self) -> bytes:
        return (self.name + ':' + ''.join(f'{k} {n};' for k, n in self.fields)).encode()

    def add(self, *values) -> None:
        """One sample: the fields' values in order (an array's elements flattened)."""
        self.rows.append(values)


def write_ulog(path: Path, topics: Sequence[Topic], start_us: int = 0) -> None:
    """Write the topics' samples to ``path``, in timestamp order (the first field)."""
    out = bytearray(MAGIC + bytes([VERSION]) + struct.pack('<Q', start_us))
    out += _message('B', bytes(16) + struct.pack('<3Q', 0, 0, 0))
    for topic in topics:
        out += _message('F', topic.format())
    for msg_id, topic in enumerate(topics):
        out += _message('A', struct.pack('<BH', 0, msg_id) + topic.name.encode())
    samples = [(row[0], msg_id, row) for msg_id, t in enumerate(topics) for row in t.rows]
    for _, msg_id, row in sorted(samples, key=lambda s: (s[0], s[1])):
        out += _message('D', struct.pack('<H', msg_id) + struct.pack(topics[msg_id].packing, *row))
    Path(path).write_bytes(bytes(out))
