"""Test helper: a channel added to an McapRecording as the recorder adds one, from its type."""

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
