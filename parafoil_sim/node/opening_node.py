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

from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from parafoil_sim.node.drop_session import (
    CHILD_FRAME_ID,
    DropSession,
    DropSettings,
    IDLE,
    orientation_xyzw,
    Tick,
)
from parafoil_sim.node.parameters import declarations
from parafoil_sim.node.prediction import BudgetedPredictor
from parafoil_sim.ros_compat import ensure_ament_prefix, fast_executor, ros_context

NODE_NAME = 'parafoil_opening'
#: Longest wait of the spin loop before it checks for SIGINT or SIGTERM, s.
SPIN_TIMEOUT_S = 0.1
DATA_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
PHASE_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


#: How long a starting node watches the graph for a live node of its own name, s. Absence can
#: only be concluded after a wait: discovery showed the first node in 0.3 to over 2.5 s on this
#: shared machine (2.5 s missed it once in 3 runs of the test). A twin not shown by then is
#: missed.
TWIN_DISCOVERY_S = 5.0


class DuplicateNodeError(RuntimeError):
    """Another opening_node with the same fully qualified name is live."""


def live_twin(node: Node, deadline_s: float) -> Optional[str]:
    """Return the name of ``node`` if the graph shows a second node of that name, else None.

    Polls the graph (discovery runs in the middleware's threads; nothing to spin) until a twin
    appears or the monotonic clock reaches ``deadline_s``.
    """
    own = node.get_fully_qualified_name()
    while True:
        names = [
            f'{namespace.rstrip("/")}/{name}'
            for name, namespace in node.get_node_names_and_namespaces()
        ]
        if names.count(own) > 1:
            return own
        if time.monotonic() >= deadline_s:
            return None
        time.sleep(0.05)  # a poll interval, not a wait for a condition


class OpeningNode(Node):
    """Steps the opening model in real time and publishes its state while a drop runs."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        deadline_s = time.monotonic() + TWIN_DISCOVERY_S
        # The deploy's prediction, bounded in wall time; the first one imports and caches.
        self._predict = BudgetedPredictor()
        self._predict.warm_up()
        twin = live_twin(self, deadline_s)  # before any service or publisher of ours exists
        if twin is not None:
            self.destroy_node()
            raise DuplicateNodeError(
                f'a node {twin} is already running; one opening_node per namespace (start this'
                f' one in another namespace: --ros-args -r __ns:=/other)'
            )
        self._names = []
        for declaration in declarations():
            self.declare_parameter(declaration.name, declaration.default, declaration.descriptor)
            self._names.append(declaration.name)
        self._velocity_pub = self.create_publisher(Float64, 'velocity', DATA_QOS)
        self._angle_pub = self.create_publisher(Float64, 'trajectory_angle', DATA_QOS)
        self._force_pub = self.create_publisher(Float64, 'opening_force', DATA_QOS)
        self._odometry_pub = self.create_publisher(Odometry, 'odometry', DATA_QOS)
        self._phase_pub = self.create_publisher(String, 'phase', PHASE_QOS)
        self._clock_pub = None  # created at the first deploy with publish_clock true
        self.create_service(Trigger, 'deploy', self._on_deploy)
        self.create_service(Trigger, 'abort', self._on_abort)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._session: Optional[DropSession] = None
        self._timer: Optional[Timer] = None
        self._last_stamp_ns = 0
        self._odometry = Odometry(child_frame_id=CHILD_FRAME_ID)
        self._velocity_msg, self._angle_msg, self._force_msg = Float64(), Float64(), Float64()
        self._clock_msg = ClockMsg()
        self._publish_phase(IDLE)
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
            prediction = self._predict(settings)  # at most PREDICTION_BUDGET_S
        except Exception as error:  # bad inputs, a failed prediction or one over its budget
            response.success = False
            response.message = f'refused: {error}'
            self.get_logger().warning(response.message)
            return response
        if settings.publish_clock and self._clock_pub is None:
            self._clock_pub = self.create_publisher(ClockMsg, '/clock', DATA_QOS)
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
        if self._timer is not None:
            self._timer.cancel()
        if phase is not None:
            self._publish_phase(phase)

    def _publish_tick(self, tick: Tick, settings: DropSettings) -> None:
        # The messages are built once and refilled: at 1000 Hz construction costs show.
        sample = tick.sample
        self._last_stamp_ns = tick.stamp_ns
        odometry = self._odometry
        stamp = odometry.header.stamp
        stamp.sec, stamp.nanosec = divmod(tick.stamp_ns, 1_000_000_000)
        if settings.publish_clock:
            self._clock_msg.clock = stamp
            self._clock_pub.publish(self._clock_msg)
        odometry.header.frame_id = settings.frame_id
        position = odometry.pose.pose.position
        position.x, position.z = sample.downrange_m, sample.altitude_m
        orientation = odometry.pose.pose.orientation
        orientation.x, orientation.y, orientation.z, orientation.w = orientation_xyzw(
            sample.path_angle_rad
        )
        odometry.twist.twist.linear.x = sample.velocity_mps  # child frame: x along the path
        self._odometry_pub.publish(odometry)
        for publisher, message, value in (
            (self._velocity_pub, self._velocity_msg, sample.velocity_mps),
            (self._angle_pub, self._angle_msg, sample.path_angle_rad),
            (self._force_pub, self._force_msg, sample.opening_force_n),
        ):
            message.data = value
            publisher.publish(message)
        for phase in tick.phases:
            self._publish_phase(phase)

    def _publish_phase(self, phase: str) -> None:
        self._phase_pub.publish(String(data=phase))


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
        except DuplicateNodeError as error:
            print(f'opening_node: {error}', file=sys.stderr)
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
