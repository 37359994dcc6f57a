"""The ``live_view`` executable: the node's topics, live, on Foxglove's WebSocket protocol.

``live_view [--ros-args -r __ns:=/parafoil -p port:=8765 ...]`` subscribes to the recorder's
topics (raw: the CDR bytes as DDS delivered them) and serves them through the Foxglove SDK
(``foxglove-sdk``) at ``ws://127.0.0.1:8765``: one channel per topic, ``cdr`` message
encoding, the ``ros2msg`` schema of the MCAP files (:mod:`.channels`). Every channel is
advertised at start, so a client connecting mid-drop sees them at once and receives the data
from then on; the last message of a latched topic (``phase``) is sent to each new subscriber.

It never slows the node: a DDS callback only hands the bytes to the SDK, which queues them per
client, at most ``client_backlog_messages`` (the oldest data message dropped when a client
does not read; a client whose control queue fills is disconnected).

A line beginning ``serving:`` on stdout says the server listens; one beginning ``ready:`` that
every topic has a matched publisher. Exit statuses (:class:`parafoil_sim.cli.ExitStatus`): 0
after SIGINT or SIGTERM; 2 for a bad parameter or a port that cannot be bound (in use), in one
line on stderr.
"""

import dataclasses
import sys
from typing import Any, Callable, Optional

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.subscription import Subscription

from .. import message_definitions
from ..cli import UsageError
from ..ros_compat import publisher_count, reader_qos
from ..ros_parameters import Declaration, declare_parameters, parameter_value
from ..ros_runner import Program, ReadyLine, run
from .channels import default_latched, default_names, default_types, live_topics, LiveTopic
from .server import (
    DEFAULT_BACKLOG,
    DEFAULT_HOST,
    DEFAULT_PORT,
    is_loopback,
    LiveServer,
    PortUnavailable,
)

NODE_NAME = 'live_view'
#: Subscription queue depth between DDS and the executor, messages per topic.
HISTORY_DEPTH = 1000
#: Period of the check of matched publishers, s.
GRAPH_PERIOD_S = 0.1


class LiveViewConfigError(UsageError):
    """A parameter live_view cannot start with; the message names it."""


@dataclasses.dataclass
class _Subscribed:
    topic: LiveTopic
    subscription: Subscription
    matched: int = 0


def _read_only(text: str, **kwargs: Any) -> ParameterDescriptor:
    return ParameterDescriptor(description=text, read_only=True, **kwargs)


def declarations() -> list[Declaration]:
    """live_view's parameters, all read at start (read only)."""
    return [
        Declaration(
            'host',
            DEFAULT_HOST,
            _read_only(
                'address to listen on; anything but localhost exposes the stream',
                type=ParameterType.PARAMETER_STRING,
            ),
        ),
        Declaration(
            'port',
            DEFAULT_PORT,
            _read_only(
                'TCP port of the WebSocket server (0: any free port, printed on stdout)',
                type=ParameterType.PARAMETER_INTEGER,
                integer_range=[IntegerRange(from_value=0, to_value=65535, step=1)],
            ),
        ),
        Declaration(
            'topics',
            default_names(),
            _read_only(
                'topics to serve, resolved in the namespace',
                type=ParameterType.PARAMETER_STRING_ARRAY,
            ),
        ),
        Declaration(
            'types',
            default_types(),
            _read_only(
                "message type of each entry of 'topics'",
                type=ParameterType.PARAMETER_STRING_ARRAY,
            ),
        ),
        Declaration(
            'transient_local_topics',
            default_latched(),
            _read_only(
                "entries of 'topics' subscribed transient local (latched: the last message is "
                'sent to each new subscriber); the others volatile',
                type=ParameterType.PARAMETER_STRING_ARRAY,
            ),
        ),
        Declaration(
            'client_backlog_messages',
            DEFAULT_BACKLOG,
            _read_only(
                'messages queued per client; past it the oldest data message is dropped for '
                'that client (a client that does not read never slows the others)',
                type=ParameterType.PARAMETER_INTEGER,
                integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=1)],
            ),
        ),
    ]


class LiveView(Node):
    """Subscribes to its topics raw and hands what arrives to a :class:`LiveServer`.

    Every topic is subscribed at start with its type, reliable, keep last
    :data:`HISTORY_DEPTH`, transient local when latched (its last message, published before
    live_view started, arrives); a check every :data:`GRAPH_PERIOD_S` prints ``ready:`` when
    every topic has a matched publisher. A callback only passes the bytes on.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            declare_parameters(self, declarations(), 'live_view')
        except ParameterException as error:  # a value of the wrong type or out of range
            raise LiveViewConfigError(f'bad parameter: {error}') from None

        def p(name: str) -> Any:
            return parameter_value(self, name)  # [] given for a list is the empty list

        names = list(p('topics'))
        latched = list(p('transient_local_topics'))
        if latched == default_latched():  # the default applies to the topics given
            latched = [name for name in latched if name in names]
        try:
            served = live_topics(names, list(p('types')), latched)
        except (ValueError, message_definitions.UnknownMessageType) as error:
            raise LiveViewConfigError(str(error)) from None
        resolved = []
        for topic in served:
            try:
                resolved.append(
                    dataclasses.replace(topic, name=self.resolve_topic_name(topic.name))
                )
            except Exception as error:  # rclpy raises several kinds for invalid names
                raise LiveViewConfigError(
                    f"parameter 'topics': invalid topic name '{topic.name}': {error}"
                ) from None
        host = str(p('host'))
        self.server = LiveServer(
            resolved,
            host=host,
            port=int(p('port')),
            backlog_messages=int(p('client_backlog_messages')),
            name=f'parafoil_sim {self.get_fully_qualified_name()}',
        )
        self._subscribed = [self._subscribe(topic) for topic in resolved]
        self._ready = ReadyLine(self)
        self._graph_timer = self.create_timer(GRAPH_PERIOD_S, self._check_graph)
        if not is_loopback(host):
            self.get_logger().warning(
                f'serving on {host}, not on localhost: anyone who can reach this host on port '
                f'{self.server.port} can read the stream (there is no authentication)'
            )
        print(
            f'serving: {self.server.url} ({len(resolved)} channels: '
            f'{", ".join(t.name for t in resolved)})',
            flush=True,
        )
        self._check_graph()

    def _subscribe(self, topic: LiveTopic) -> _Subscribed:
        qos = reader_qos(topic.latched, HISTORY_DEPTH)
        subscription = self.create_subscription(
            message_definitions.message_class(topic.type_name),
            topic.name,
            self._forwarder(topic.name),
            qos,
            raw=True,
        )
        return _Subscribed(topic, subscription)

    def _forwarder(self, name: str) -> Callable[[bytes], None]:
        forward = self.server.forward
        return lambda data: forward(name, data)

    def _check_graph(self) -> None:
        for entry in self._subscribed:
            matched = publisher_count(self, entry.subscription)
            if matched != entry.matched:
                self.get_logger().info(f'{entry.topic.name}: {matched} matched publisher(s)')
                entry.matched = matched
        missing = [e.topic.name for e in self._subscribed if not e.matched]
        self._ready.update(missing, len(self._subscribed), f'serving {self.server.url}')

    def close(self) -> None:
        """Stop the server (its clients are disconnected) and the graph check."""
        self._graph_timer.cancel()
        self.server.stop()


USAGE = """usage: live_view [-h] [--ros-args [-r __ns:=/parafoil] [-p NAME:=VALUE] ...]

Serves the node's topics live on Foxglove's WebSocket protocol (foxglove-sdk), by default at
ws://127.0.0.1:8765: open it in Foxglove (Open connection, Foxglove WebSocket) with
config/foxglove_layout.json. Parameters: host (127.0.0.1; anything else exposes the stream to
the network), port (8765), topics, types, transient_local_topics (as the recorder),
client_backlog_messages (1024). SIGINT or SIGTERM stop it. Exit status 0, or 2 for a bad
parameter or a port in use. See docs/live_view.md."""


def _end(node: LiveView, failure: Optional[Exception]) -> None:
    node.close()


PROGRAM = Program(
    'live_view',
    build=lambda stop: LiveView(),
    help_text=lambda: USAGE,
    refused=(PortUnavailable,),
    end=_end,
)


def main(args: Optional[list[str]] = None) -> int:
    """Serve until SIGINT or SIGTERM; exit status 0, or 2 for bad input or a port in use."""
    return run(PROGRAM, args)


if __name__ == '__main__':
    sys.exit(main())
