"""What ``live_view`` serves: one Foxglove channel per topic, as the recorder's MCAP channels.

Pure Python (no rclpy, no foxglove): the topic list is the recorder's default list
(:func:`parafoil_sim.topics.recorded`), the schema of each channel the ``ros2msg`` text that
the recorder writes into its files (:mod:`parafoil_sim.message_definitions`), so a
Foxglove client decodes the live stream exactly as it decodes a recording.
"""

from dataclasses import dataclass

from .. import message_definitions, topics

#: Message encoding of every channel: the CDR bytes as they arrived from DDS.
MESSAGE_ENCODING = 'cdr'
#: Schema encoding of every channel, as in the MCAP files.
SCHEMA_ENCODING = 'ros2msg'


@dataclass(frozen=True)
class LiveTopic:
    """One topic served live: its name as given (relative), type, schema text, durability."""

    name: str
    type_name: str
    schema: str
    latched: bool


def default_names() -> list[str]:
    """Default ``topics`` parameter: the recorder's default topics."""
    return topics.recorded_names()


def default_types() -> list[str]:
    """Default ``types`` parameter, one per entry of :func:`default_names`."""
    return topics.recorded_types()


def default_latched() -> list[str]:
    """Default ``transient_local_topics``: the latched topics of the contract (``phase``)."""
    return [t.name for t in topics.recorded() if t.qos.transient_local]


def live_topics(names: list[str], types: list[str], latched: list[str]) -> list[LiveTopic]:
    """The topics to serve, latched ones last, each with its ``ros2msg`` schema.

    Latched topics are subscribed last: DDS announces a process's readers in creation order,
    so the latched message arriving (the publisher matched that reader) tells that the
    publisher matched the other readers too.

    Raises
    ------
    ValueError
        When the lists do not pair up or a latched name is not in ``names``.
    message_definitions.UnknownMessageType
        When a type is not installed (the message names it).
    """
    if not names:
        raise ValueError("parameter 'topics' is empty: nothing to serve")
    if len(types) != len(names):
        raise ValueError(
            f"parameters 'topics' ({len(names)} entries) and 'types' ({len(types)} entries) "
            'must have the same length'
        )
    unknown = sorted(set(latched) - set(names))
    if unknown:
        raise ValueError(
            f"parameter 'transient_local_topics': {', '.join(unknown)} not in 'topics'"
        )
    served = []
    for name, type_name in zip(names, types, strict=True):
        full = message_definitions.parse_type_name(type_name).full
        served.append(
            LiveTopic(name, full, message_definitions.message_definition(full), name in latched)
        )
    return sorted(served, key=lambda t: t.latched)
