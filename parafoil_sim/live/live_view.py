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
import signal
import sys
import threading
from typing import Any, Callable

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription

from ..cli import ExitStatus, UsageError
from ..recorder import message_definitions
from ..ros_compat import (
    ensure_environment,
    fast_executor,
    own_arguments,
    publisher_count,
    ros_context,
)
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
#: Longest wait of one spin, s: how soon a signal is seen.
SPIN_TIMEOUT_S = 0.1


class LiveViewConfigError(ValueError):
    """A parameter live_view cannot start with; the message names it."""


@dataclasses.dataclass
class _Subscribed:
    topic: LiveTopic
    subscription: Subscription
    matched: int = 0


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
            self._declare_parameters()
        except ParameterException as error:  # a value of the wrong type or out of range
            raise LiveViewConfigError(f'bad parameter: {error}') from None
        p = self.get_parameter
        names = list(p('topics').value)
        latched = list(p('transient_local_topics').value or [])
        if latched == default_latched():  # the default applies to the topics given
            latched = [name for name in latched if name in names]
        try:
            served = live_topics(names, list(p('types').value), latched)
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
        host = str(p('host').value)
        self.server = LiveServer(
            resolved,
            host=host,
            port=int(p('port').value),
            backlog_messages=int(p('client_backlog_messages').value),
            name=f'parafoil_sim {self.get_fully_qualified_name()}',
        )
        self._subscribed = [self._subscribe(topic) for topic in resolved]
        self._ready = False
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

    def _declare_parameters(self) -> None:
        def describe(text: str, **kwargs: Any) -> ParameterDescriptor:
            return ParameterDescriptor(description=text, read_only=True, **kwargs)

        self.declare_parameter(
            'host',
            DEFAULT_HOST,
            describe('address to listen on; anything but localhost exposes the stream'),
        )
        self.declare_parameter(
            'port',
            DEFAULT_PORT,
            describe(
                'TCP port of the WebSocket server (0: any free port, printed on stdout)',
                integer_range=[IntegerRange(from_value=0, to_value=65535, step=1)],
            ),
        )
        self.declare_parameter(
            'topics', default_names(), describe('topics to serve, resolved in the namespace')
        )
        self.declare_parameter(
            'types', default_types(), describe("message type of each entry of 'topics'")
        )
        self.declare_parameter(
            'transient_local_topics',
            default_latched(),
            describe(
                "entries of 'topics' subscribed transient local (latched: the last message is "
                'sent to each new subscriber); the others volatile',
                type=ParameterType.PARAMETER_STRING_ARRAY,
            ),
        )
        self.declare_parameter(
            'client_backlog_messages',
            DEFAULT_BACKLOG,
            describe(
                'messages queued per client; past it the oldest data message is dropped for '
                'that client (a client that does not read never slows the others)',
                integer_range=[IntegerRange(from_value=1, to_value=1_000_000, step=1)],
            ),
        )

    def _subscribe(self, topic: LiveTopic) -> _Subscribed:
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1 if topic.latched else HISTORY_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if topic.latched
            else DurabilityPolicy.VOLATILE,
        )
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
        if not missing and not self._ready:
            self._ready = True
            print(
                f'ready: every topic has a matched publisher ({len(self._subscribed)} topics); '
                f'serving {self.server.url}',
                flush=True,
            )
        elif missing and self._ready:
            self._ready = False
            self.get_logger().warning(f'not ready: no publisher of {", ".join(missing)}')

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


def main(args: list[str] | None = None) -> int:
    """Serve until SIGINT or SIGTERM; exit status 0, or 2 for bad input or a port in use."""
    argv = list(sys.argv if args is None else args)
    ensure_environment()
    try:
        own = own_arguments(argv)
    except UsageError as error:
        print(f'live_view: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    if own in (['-h'], ['--help']):
        print(USAGE)
        return ExitStatus.OK
    if own:
        print(f'live_view: unknown argument {own[0]!r}; see live_view --help', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    stop = threading.Event()
    previous = {
        s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        with ros_context(argv, signal_handler_options=SignalHandlerOptions.NO):
            node = LiveView()
            executor = fast_executor()
            executor.add_node(node)
            try:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            finally:
                node.close()
                executor.shutdown()
                node.destroy_node()
    except (UsageError, LiveViewConfigError, PortUnavailable) as error:
        print(f'live_view: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
