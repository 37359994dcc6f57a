"""Test helpers for recordings: a channel added to an McapRecording as the recorder adds one,
from its type; the messages of a file the recorder is still writing."""

from io import BytesIO
from pathlib import Path
import struct

from mcap.exceptions import McapError
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
import zstandard

from parafoil_sim import message_definitions
from parafoil_sim.recorder.mcap_file import McapRecording
from parafoil_sim.recorder.rosbag2_metadata import qos_dict


def add_typed_channel(rec: McapRecording, topic: str, type_name: str, **kwargs) -> int:
    """``rec.add_channel`` with the message definition and type hash of ``type_name``."""
    return rec.add_channel(
        topic,
        type_name,
        message_definitions.message_definition(type_name),
        [qos_dict()],
        message_definitions.type_hash(type_name),
        **kwargs,
    )


def on_disk(path: Path) -> list[tuple[str, bytes]]:
    """(topic, CDR bytes) of every message that reached the disk of a file being written.

    The recorder flushes whole chunks; a file still being written ends in a partial record (no
    footer yet, maybe half a chunk): what comes before it is what was flushed.
    """
    channels, messages = {}, []
    reader = StreamReader(BytesIO(path.read_bytes()), skip_magic=False)
    try:
        for record in reader.records:
            if isinstance(record, Channel):
                channels[record.id] = record.topic
            elif isinstance(record, Message):
                messages.append((channels[record.channel_id], record.data))
    except (McapError, EOFError, ValueError, struct.error, zstandard.ZstdError):
        pass  # the partial record at the end of what reached the disk so far
    return messages
