"""``opening_node``: the real-time opening simulator that GNC engineers run beside their stack.

A thin shell: parameters, services and publishers here; the drop itself (snapshot, clock,
stepping, phases) is :class:`parafoil_sim.node.drop_session.DropSession`, and the physics is
the model's stepper. Run ``opening_node --ros-args -r __ns:=/parafoil``, then call the
``deploy`` service (or the ``deploy`` executable). See docs/node.md.
"""

import signal
import sys
import threading
import time
from typing import Any, Optional

from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.timer import Timer
from std_srvs.srv import Trigger

from parafoil_sim import topics
from parafoil_sim.model import compiled
from parafoil_sim.node.drop_session import (
    DropSession,
    DropSettings,
    IDLE,
    Phase,
    predict,
    Tick,
)
from parafoil_sim.node.health import drop_status
from parafoil_sim.node.parameters import declarations
from parafoil_sim.node.telemetry_messages import TickMessages
from parafoil_sim.ros_compat import ensure_ament_prefix, fast_executor, ros_context

NODE_NAME = 'parafoil_opening'
#: Longest wait of the spin loop before it checks for SIGINT or SIGTERM, s.
SPIN_TIMEOUT_S = 0.1
#: Period of /diagnostics, s.
DIAGNOSTICS_PERIOD_S = 1.0


class OpeningNode(Node):
    """Steps the opening model in real time and publishes its state while a drop runs."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._names = []
        for declaration in declarations():
            self.declare_parameter(declaration.name, declaration.default, declaration.descriptor)
            self._names.append(declaration.name)
        self._messages = TickMessages(NODE_NAME)
        self._tick_pubs = [self._publisher(t) for t in topics.TICK_TOPICS]  # in TICK_TOPICS order
        self._phase_pub = self._publisher(topics.PHASE)
        self._diagnostics_pub = self._publisher(topics.DIAGNOSTICS)
        self._clock_pub = None  # created at the first deploy with publish_clock true
        self._drops_completed = 0
        self.create_service(Trigger, 'deploy', self._on_deploy)
        self.create_service(Trigger, 'abort', self._on_abort)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._session: Optional[DropSession] = None
        self._timer: Optional[Timer] = None
        self._last_stamp_ns = 0
        self._publish_phase(IDLE)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=self._steady)
        self.get_logger().info('ready: call deploy to start a drop')

    @property
    def active(self) -> bool:
        """True while a drop runs."""
        return self._session is not None and not self._session.finished

    def _on_deploy(self, request: Trigger.Request, response: Trigger.Response):
        if self.active:
            session = self._session
            response.success = False
            response.message = (
                f'refused: a drop is active (phase {session.phase}, t = {session.time_s:.3f} s'
                f' of {session.settings.end_time_s:.3f} s); call abort first'
            )
            return response
        values = {name: self.get_parameter(name).value for name in self._names}
        try:
            settings = DropSettings.from_values(values)
            prediction = predict(settings)
        except Exception as error:  # bad inputs (InputError) or a failed prediction
            response.success = False
            response.message = f'refused: {error}'
            self.get_logger().warning(response.message)
            return response
        if settings.publish_clock and self._clock_pub is None:
            self._clock_pub = self._publisher(topics.CLOCK)
        epoch_ns = max(time.time_ns(), self._last_stamp_ns + 1)
        self._session = DropSession(settings, time.monotonic(), epoch_ns)
        self._restart_timer(settings.period_s)
        self._run_tick(self._session.wall_start_s)  # the state at t = 0, stamped epoch_ns
        response.success = True
        response.message = prediction.reply()
        self.get_logger().info(response.message)
        return response

    def _on_abort(self, request: Trigger.Request, response: Trigger.Response):
        if not self.active:
            phase = IDLE if self._session is None else self._session.phase
            response.success = False
            response.message = f'refused: no drop is active (phase {phase})'
            return response
        time_s = self._session.time_s
        self._end_drop(self._session.abort())
        response.success = True
        response.message = f'aborted at t = {time_s:.3f} s'
        self.get_logger().info(response.message)
        return response

    def _on_timer(self) -> None:
        if not self.active:
            self._timer.cancel()
            return
        self._run_tick(time.monotonic())

    def _run_tick(self, wall_now_s: float) -> None:
        session = self._session
        try:
            tick = session.tick(wall_now_s)
            self._publish_tick(tick, session.settings)
        except Exception as error:  # a failed tick ends the drop, never the node
            if not self.context.ok():
                return  # SIGINT or SIGTERM shut the context down during the tick: exit quietly
            self.get_logger().error(
                f'tick failed at t = {session.time_s:.3f} s: {error!r}; drop aborted'
            )
            self._end_drop(session.abort())
            return
        if tick.finished:
            self._end_drop(None)
            self.get_logger().info(
                f'drop ended ({session.phase}) at t = {tick.time_s:.3f} s; largest opening force'
                f' {session.largest_force_n:.1f} N'
            )

    def _restart_timer(self, period_s: float) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(period_s, self._on_timer, clock=self._steady)

    def _end_drop(self, phase: Optional[str]) -> None:
        self._drops_completed += 1
        if self._timer is not None:
            self._timer.cancel()
        if phase is not None:
            self._publish_phase(phase)

    def _publisher(self, topic: topics.Topic):
        return self.create_publisher(
            topic.message_class(), topic.name, topics.qos_profile(topic.qos)
        )

    def _publish_tick(self, tick: Tick, settings: DropSettings) -> None:
        # The messages are built once and refilled (telemetry_messages): at 1000 Hz
        # construction costs show. Every message of the tick carries the odometry's stamp.
        self._last_stamp_ns = tick.stamp_ns
        messages = self._messages.fill(tick, settings)
        if settings.publish_clock:
            self._clock_pub.publish(self._messages.clock)
        for publisher, message in zip(self._tick_pubs, messages, strict=True):
            publisher.publish(message)
        for phase in tick.phases:
            self._publish_phase(phase)

    def _publish_diagnostics(self) -> None:
        status = drop_status(self._session, time.monotonic(), self._drops_completed)
        message = self._messages.diagnostics(status, self.get_clock().now().to_msg())
        self._diagnostics_pub.publish(message)

    def _publish_phase(self, phase: str) -> None:
        self._phase_pub.publish(self._messages.phase(Phase(phase).value))


def main(args: Optional[list[str]] = None) -> int:
    """Run the node until SIGINT or SIGTERM; exit status 0 (2 for a bad parameter at start).

    The signals only set a flag that the spin loop checks (at least every 0.1 s), and the
    context is shut down after the loop: rclpy's own handlers shut it down at once, which
    races with a callback or a wait set in progress and can end in an RCLError traceback.
    The executor is rclpy's EventsExecutor (C++) where the distribution has it: at 1000 Hz
    it costs about half the CPU per tick of the SingleThreadedExecutor (bench/bench_node.py,
    docs/node.md).
    """
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    ensure_ament_prefix()
    compiled.warm_up()  # numba's start-up now, not in the first deploy or tick
    with ros_context(args, signal_handler_options=SignalHandlerOptions.NO):
        try:
            node = OpeningNode()
        except ParameterException as error:  # a bad -p or params-file value at start
            print(
                f'opening_node: {error}; numeric parameters are doubles within their range'
                f' (write 250.0, not 250)',
                file=sys.stderr,
            )
            return 2
        executor = fast_executor()
        executor.add_node(node)
        try:
            while not stop.is_set():
                executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        finally:
            executor.shutdown()
            node.destroy_node()
    return 0
