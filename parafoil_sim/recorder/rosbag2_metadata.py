"""What makes an MCAP file a rosbag2 recording: the ``ros2`` profile's names and metadata.

rosbag2's MCAP storage plugin reads, beside the messages, the header profile ``ros2``,
schemas in ``ros2msg`` encoding, channels in ``cdr`` with two metadata keys
(``offered_qos_profiles``, the publishers' QoS in rosbag2's YAML form, and
``topic_type_hash``), and at the end a metadata record ``rosbag2`` whose
``serialized_metadata`` is the bag's metadata YAML (version 9). This module writes (and, for
``recorder --recover``, reads back) those texts; the chunk writer
(:mod:`.mcap_file`) puts them in the file. Nothing here imports rclpy.
"""

from dataclasses import dataclass
from typing import Any, Mapping, Optional

import yaml

PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
METADATA_NAME = 'rosbag2'
METADATA_KEY = 'serialized_metadata'
BAG_METADATA_VERSION = 9
QOS_KEY = 'offered_qos_profiles'
TYPE_HASH_KEY = 'topic_type_hash'
INFINITE_NS = 2**63 - 1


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


def channel_metadata(topic: TopicRecord) -> dict[str, str]:
    """The metadata of a topic's channel: its offered QoS (YAML) and its type hash."""
    return {QOS_KEY: dump_yaml(topic.offered_qos_profiles), TYPE_HASH_KEY: topic.type_hash}


def topic_record_from_channel(
    topic: str, type_name: str, metadata: Mapping[str, str]
) -> TopicRecord:
    """Read a channel's metadata back (``--recover``); what does not parse is left empty."""
    try:
        profiles = yaml.safe_load(metadata.get(QOS_KEY, '')) or []
    except yaml.YAMLError:
        profiles = []
    return TopicRecord(
        topic,
        type_name,
        profiles if isinstance(profiles, list) else [],
        metadata.get(TYPE_HASH_KEY, ''),
    )


def bag_metadata_yaml(
    file_name: str,
    topics: list[TopicRecord],
    start_ns: Optional[int],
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


def bag_ros_distro(metadata: Mapping[str, str]) -> str:
    """The ``ros_distro`` of a ``rosbag2`` metadata record's YAML, or '' if it has none."""
    try:
        bag = yaml.safe_load(metadata.get(METADATA_KEY, '')) or {}
    except yaml.YAMLError:
        return ''
    return str(bag.get('ros_distro', '')) if isinstance(bag, dict) else ''
