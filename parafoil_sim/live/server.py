"""The WebSocket side of ``live_view``: a Foxglove SDK server with one channel per topic.

No rclpy here: :class:`LiveServer` takes the CDR bytes of a topic (:meth:`LiveServer.forward`)
and hands them to the SDK, which queues them per client, at most ``backlog_messages`` (the
oldest data message dropped first; a client whose control queue fills is disconnected), so a
client that does not read never blocks the caller or the other clients. Every channel is
advertised at start, so a client that connects mid-drop sees them all at once. The last
message of a latched topic is kept and sent to each new subscriber of its channel.
"""

import ipaddress
import threading
import time

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener

from .channels import LiveTopic, MESSAGE_ENCODING, SCHEMA_ENCODING

DEFAULT_HOST = '127.0.0.1'
DEFAULT_PORT = 8765
#: Messages queued per client before the oldest data message is dropped (the SDK's default).
DEFAULT_BACKLOG = 1024


class PortUnavailable(OSError):
    """The server could not bind its address (a port in use, an address not on this host)."""


def is_loopback(host: str) -> bool:
    """True when ``host`` is reachable from this machine only (127.0.0.0/8, ::1, localhost)."""
    if host == 'localhost':
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def websocket_url(host: str, port: int) -> str:
    """``ws://host:port``, an IPv6 address in brackets (``ws://[::1]:8765``, RFC 3986)."""
    try:
        ipv6 = ipaddress.ip_address(host).version == 6
    except ValueError:  # a name (localhost)
        ipv6 = False
    return f'ws://[{host}]:{port}' if ipv6 else f'ws://{host}:{port}'


class _Channel:
    """One topic's channel and, for a latched topic, its last message."""

    def __init__(self, topic: LiveTopic, context: foxglove.Context) -> None:
        self.topic = topic
        self.channel = foxglove.Channel(
            topic.name,
            message_encoding=MESSAGE_ENCODING,
            schema=foxglove.Schema(
                name=topic.type_name,
                encoding=SCHEMA_ENCODING,
                data=topic.schema.encode('utf-8'),
            ),
            context=context,
        )
        self.last: tuple[bytes, int] | None = None  # latched: CDR bytes, log time (ns)


class LiveServer(ServerListener):
    """A Foxglove WebSocket server serving ``topics`` (names already resolved).

    It is its own server listener: :meth:`on_subscribe` replays the latched messages; the
    other callbacks keep the SDK's defaults (:class:`foxglove.websocket.ServerListener`).

    Raises
    ------
    PortUnavailable
        When the address cannot be bound (the port is in use, the host is not this one).
    """

    def __init__(
        self,
        topics: list[LiveTopic],
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        backlog_messages: int = DEFAULT_BACKLOG,
        name: str = 'parafoil_sim live_view',
    ) -> None:
        self.host = host
        self._lock = threading.Lock()  # the latched messages, shared with the SDK's thread
        self._context = foxglove.Context()  # this server's channels only, not the global ones
        self._channels = {t.name: _Channel(t, self._context) for t in topics}
        self._by_id = {c.channel.id(): c for c in self._channels.values()}
        try:
            self._server = foxglove.start_server(
                name=name,
                host=host,
                port=port,
                server_listener=self,
                supported_encodings=[MESSAGE_ENCODING],
                context=self._context,
                message_backlog_size=backlog_messages,
            )
        except RuntimeError as error:  # the SDK's error for a bind that failed
            reason = str(error).removeprefix('FoxgloveError: ')
            raise PortUnavailable(f'cannot serve on {host}:{port}: {reason}') from None
        self.port = self._server.port

    @property
    def url(self) -> str:
        """The server's address, ``ws://host:port`` (:func:`websocket_url`)."""
        return websocket_url(self.host, self.port)

    def forward(self, name: str, data: bytes) -> None:
        """Send the CDR bytes of a message of topic ``name`` to every subscribed client."""
        served = self._channels[name]
        now = time.time_ns()
        if served.topic.latched:
            with self._lock:
                served.last = (data, now)
                served.channel.log(data, log_time=now)
        else:
            served.channel.log(data, log_time=now)

    # foxglove.websocket.ServerListener: called in the SDK's thread.
    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        """Send the last message of a latched topic to the client that subscribed."""
        served = self._by_id.get(channel.id)
        if served is None or not served.topic.latched:
            return
        with self._lock:
            if served.last is not None:
                data, log_time = served.last
                served.channel.log(data, log_time=log_time, sink_id=client.id)

    def stop(self) -> None:
        """Stop the server; its clients are disconnected."""
        self._server.stop()
