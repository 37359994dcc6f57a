"""``opening_node``: the real-time opening simulator that GNC engineers run beside their stack.

A thin shell: parameters, services and publishers here; the drop itself (snapshot, clock,
stepping, phases) is :class:`parafoil_sim.node.drop_session.DropSession`, and the physics is
the model's stepper. Run ``opening_node --ros-args -r __ns:=/parafoil``, then call the
``deploy`` service (or the ``deploy`` executable). See docs/node.md.
"""

import threading
import time
from typing import Any, Mapping, Optional

from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.timer import Timer
from std_srvs.srv import Trigger

from parafoil_sim import topics
from parafoil_sim.cli import UsageError
from parafoil_sim.model.stepper import Phase
from parafoil_sim.model.warm_up import warm_up
from parafoil_sim.node.brake_commands import BrakeCommands
from parafoil_sim.node.drop_session import DropSession, Tick
from parafoil_sim.node.drop_settings import DropSettings, IDLE, LANDED
from parafoil_sim.node.health import drop_status
from parafoil_sim.node.parameters import (
    as_doubles,
    declarations,
    profile_refusal,
    refusal,
    start_overrides,
    start_setting,
    TWIN_WATCH_SPEC,
)
from parafoil_sim.node.prediction import BudgetedPredictor
from parafoil_sim.node.services import ABORT, DEPLOY, DEPLOY_WITH_PARAMETERS, service_qos
from parafoil_sim.node.telemetry_messages import TickMessages
from parafoil_sim.ros_compat import (
    add_pre_set_callback,
    isolate_from_graph,
    rewrite_overrides,
    ros_context,
)
from parafoil_sim.ros_parameters import declare_parameters, unknown_parameter
from parafoil_sim.ros_runner import Program, run, StartInterrupted

NODE_NAME = 'parafoil_opening'
#: The executable's name, in its messages.
PROG = 'opening_node'
#: Period of /diagnostics, s.
DIAGNOSTICS_PERIOD_S = 1.0


class DuplicateNodeError(UsageError):
    """Another opening_node with the same fully qualified name is live (exit 2)."""


def live_twin(
    node: Node, deadline_s: float, stop: Optional[threading.Event] = None
) -> Optional[str]:
    """Return the name of ``node`` if the graph shows a second node of that name, else None.

    Polls the graph (discovery runs in the middleware's threads; nothing to spin) until a twin
    appears or the monotonic clock reaches ``deadline_s``; raises :class:`StartInterrupted`
    as soon as ``stop`` is set.
    """
    own = node.get_fully_qualified_name()
    stop = threading.Event() if stop is None else stop
    while True:
        names = [
            f'{namespace.rstrip("/")}/{name}'
            for name, namespace in node.get_node_names_and_namespaces()
        ]
        if names.count(own) > 1:
            return own
        if time.monotonic() >= deadline_s:
            return None
        if stop.wait(0.05):  # a poll interval, not a wait for a condition
            raise StartInterrupted('stopped while starting')


class OpeningNode(Node):
    """Steps the opening model in real time and publishes its state while a drop runs."""

    def __init__(
        self, guard: bool = True, stop: Optional[threading.Event] = None, **kwargs: Any
    ) -> None:
        """``guard`` False (for ``--help``): no prediction worker, no watch for a twin.

        ``stop`` set (SIGINT, SIGTERM) during the start raises :class:`StartInterrupted`.
        """
        super().__init__(NODE_NAME, **kwargs)
        # Every route that sets a parameter meets the model's bounds here, -p and params file
        # included (checked before the first declaration, in the model's words), and a name
        # the node does not declare is refused (declare_parameters, below).
        overrides = rewrite_overrides(self, start_overrides)
        known = [*self.list_parameters([], 0).names, *(d.name for d in declarations())]
        reason = (
            unknown_parameter([p.name for p in overrides], known, PROG)
            or refusal(overrides)
            or profile_refusal({p.name: p.value for p in overrides})
        )
        if reason is not None:
            raise UsageError(reason)
        add_pre_set_callback(self, as_doubles)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._predict: Optional[BudgetedPredictor] = None
        self._prediction = None  # of the current (or last) drop
        if guard:
            deadline_s = time.monotonic() + start_setting(overrides, TWIN_WATCH_SPEC)
            # The deploy's prediction, bounded in wall time: its worker process starts now and
            # imports the model while the graph is watched (warm_up waits for it after).
            self._predict = BudgetedPredictor()
            try:
                twin = live_twin(self, deadline_s, stop)  # before any service of ours exists
            except StartInterrupted:
                self._predict.close()
                self.destroy_node()
                raise
            if twin is not None:
                self._predict.close()
                self.destroy_node()
                raise DuplicateNodeError(
                    f'a node {twin} is already running; one opening_node per namespace (start'
                    f' this one in another namespace: --ros-args -r __ns:=/other)'
                )
            self._predict.warm_up()
        declare_parameters(self, declarations(), PROG)
        self._names = [declaration.name for declaration in declarations()]
        self._messages = TickMessages(NODE_NAME)
        self._tick_pubs = [self._publisher(t) for t in topics.TICK_TOPICS]  # in TICK_TOPICS order
        self._path_pub = self._publisher(topics.PATH)
        self._landing_pub = self._publisher(topics.LANDING)
        self._phase_pub = self._publisher(topics.PHASE)
        self._diagnostics_pub = self._publisher(topics.DIAGNOSTICS)
        self._clock_pub = None  # created at the first deploy with publish_clock true
        self._brakes = BrakeCommands()
        command = topics.BRAKE_COMMAND
        self.create_subscription(
            command.message_class(),
            command.name,
            self._on_brake_command,
            topics.qos_profile(command.qos),
        )
        self._drops_completed = 0
        qos = service_qos()  # deep enough for a burst of requests (node/services.py)
        self.create_service(Trigger, DEPLOY, self._on_deploy, qos_profile=qos)
        self.create_service(
            SetParametersAtomically,
            DEPLOY_WITH_PARAMETERS,
            self._on_deploy_with_parameters,
            qos_profile=qos,
        )
        self.create_service(Trigger, ABORT, self._on_abort, qos_profile=qos)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._session: Optional[DropSession] = None
        self._timer: Optional[Timer] = None
        self._last_stamp_ns = 0
        self._publish_phase(IDLE)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=self._steady)
        if stop is not None and stop.is_set():  # a signal during the start: never say ready
            if self._predict is not None:
                self._predict.close()
            self.destroy_node()
            raise StartInterrupted('stopped while starting')
        self.get_logger().info('ready: call deploy to start a drop')

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        reason = refusal(parameters)
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def stop_drop(self, timeout_s: float = 1.0) -> None:
        """End an active drop with phase ``aborted`` and wait (bounded) for it to be delivered.

        Called when the node is stopped (SIGINT, SIGTERM), so that followers of ``phase``
        see the drop end instead of waiting for one that will never come.
        """
        if not self.active:
            return
        self._end_drop(self._session.abort())
        self._phase_pub.wait_for_all_acked(Duration(seconds=timeout_s))

    @property
    def active(self) -> bool:
        """True while a drop runs."""
        return self._session is not None and not self._session.finished

    def _on_deploy(self, request: Trigger.Request, response: Trigger.Response):
        response.success, response.message = False, self._busy()
        if not response.message:
            values = {name: self.get_parameter(name).value for name in self._names}
            response.success, response.message = self._deploy(values)
        return response

    def _on_deploy_with_parameters(
        self,
        request: SetParametersAtomically.Request,
        response: SetParametersAtomically.Response,
    ):
        """Set the request's parameters and deploy, in this one callback: all or nothing.

        The executor runs one callback at a time, so no other call (a parameter service, a
        second deploy) comes between the check, the set and the start of the drop.
        """
        result = response.result
        result.successful, result.reason = False, self._busy()
        if result.reason:
            return response
        try:
            requested = as_doubles([Parameter.from_parameter_msg(p) for p in request.parameters])
        except ValueError as error:  # a parameter type that does not exist
            result.reason = f'refused: {error}'
            return response
        reason = unknown_parameter([p.name for p in requested], self._names, PROG) or refusal(
            requested
        )
        if reason is not None:
            result.reason = f'refused: {reason}'
            return response
        values = {name: self.get_parameter(name).value for name in self._names}
        values.update({p.name: p.value for p in requested})
        commit = (lambda: self.set_parameters_atomically(requested)) if requested else None
        result.successful, result.reason = self._deploy(values, commit)
        return response

    def _busy(self) -> str:
        """Why a deploy is refused now (a drop is active), or ``''``."""
        if not self.active:
            return ''
        session = self._session
        return (
            f'refused: a drop is active (phase {session.phase}, t = {session.time_s:.3f} s'
            f' of {session.end_time_s:.3f} s); call abort first'
        )

    def _deploy(self, values: Mapping[str, Any], commit=None) -> tuple[bool, str]:
        """Start a drop with ``values`` (no drop is active); return (accepted, the reply).

        ``commit`` (if given) is called once the drop is known to be accepted, before it
        starts; it sets the parameters of an atomic deploy and returns their result.
        """
        try:
            settings = DropSettings.from_values(values)
            prediction = self._predict(settings)  # at most PREDICTION_BUDGET_S
        except Exception as error:  # bad inputs, a failed prediction or one over its budget
            message = f'refused: {error}'
            self.get_logger().warning(message)
            return False, message
        if commit is not None:
            committed = commit()
            if not committed.successful:  # rclpy's type check of a bool or string parameter
                return False, f'refused: {committed.reason}'
        if settings.publish_clock and self._clock_pub is None:
            self._clock_pub = self._publisher(topics.CLOCK)
        epoch_ns = max(time.time_ns(), self._last_stamp_ns + 1)
        self._session = DropSession(settings, time.monotonic(), epoch_ns)
        self._session.set_brake_command(self._brakes.command.left, self._brakes.command.right)
        self._restart_timer(settings.period_s)
        self._run_tick(self._session.wall_start_s)  # the state at t = 0, stamped epoch_ns
        self._prediction = prediction  # its snatch peak goes to /diagnostics
        message = prediction.reply()
        self.get_logger().info(message)
        return True, message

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

    def _on_brake_command(self, message: Any) -> None:
        # No logger call here: an ignored command is only counted (a throttled warning call
        # cost 370 us, and a flood of them stalled the timer and the services; issue 28). The
        # diagnostics timer warns once per period with the counts.
        brakes = self._brakes
        if brakes.offer(message.data) and self.active:
            self._session.set_brake_command(brakes.command.left, brakes.command.right)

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
            landing = '' if session.landing is None else f'; {session.landing.text()}'
            self.get_logger().info(
                f'drop ended ({session.phase}) at t = {tick.time_s:.3f} s; largest opening force'
                f' {session.largest_force_n:.1f} N{landing}'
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
        session = self._session
        if tick.path_due:
            self._path_pub.publish(self._messages.fill_path(session.track))
        if LANDED in tick.phases and session.landing is not None:  # before the phase itself
            self._landing_pub.publish(self._messages.landing(session.landing))
        for phase in tick.phases:
            self._publish_phase(phase)

    def _publish_diagnostics(self) -> None:
        warning = self._brakes.take_warning()  # one line per period for the ignored commands
        if warning is not None:
            self.get_logger().warning(warning)
        status = drop_status(
            self._session, time.monotonic(), self._drops_completed, self._brakes,
            self._prediction,
        )  # fmt: skip
        message = self._messages.diagnostics(status, self.get_clock().now().to_msg())
        self._diagnostics_pub.publish(message)

    def _publish_phase(self, phase: str) -> None:
        self._phase_pub.publish(self._messages.phase(Phase(phase).value))


USAGE = """usage: opening_node [-h] [--ros-args [-r __ns:=/parafoil] [-p NAME:=VALUE]
                    [--params-file FILE] ...]

The real-time opening simulator: call its deploy service (or the deploy executable) to start
a drop; it publishes the state at update_rate_hz while the drop runs. SIGINT or SIGTERM stop
it (an active drop is ended with phase aborted first). Exit status 0, or 2 for a bad
parameter, params file, name or namespace at start. Topic and service names are relative:
-r __ns:=/parafoil moves them all. An integer is taken for a floating-point parameter
(-p load_mass_kg:=250). See docs/node.md."""


def describe() -> str:
    """Return the ``--help`` text: usage, then the parameters, services and topics.

    They are read from an :class:`OpeningNode` built in a context with discovery off (it
    never joins a graph), so the text lists what the node really declares and creates.
    """
    isolate_from_graph()
    quiet = ['--ros-args', '--log-level', 'fatal', '--disable-rosout-logs']
    with ros_context([NODE_NAME, *quiet, '--disable-external-lib-logs']):
        node = OpeningNode(guard=False)
        try:
            lines = [USAGE, '', 'parameters (name, default: description; allowed values):']
            for declaration in declarations():
                descriptor = node.describe_parameter(declaration.name)
                allowed = descriptor.additional_constraints
                lines.append(
                    f'  {declaration.name}, {declaration.default!r}: {descriptor.description}'
                    + (f'; {allowed}' if allowed else '')
                )
            lines.append('services:')
            for service in node.services:
                if not service.srv_name.lstrip('/').startswith(f'{NODE_NAME}/'):
                    lines.append(
                        f'  {service.srv_name.lstrip("/")}: {_type_name(service.srv_type)}'
                    )
            lines.append(f'  and the standard parameter services under {NODE_NAME}/')
            lines.append('topics (published while a drop runs; phase latched, sent on change):')
            for publisher in node.publishers:
                name = publisher.topic_name
                if name not in ('/rosout', '/parameter_events'):
                    lines.append(f'  {name.lstrip("/")}: {_type_name(publisher.msg_type)}')
            lines.append('  /clock: rosgraph_msgs/msg/Clock, with publish_clock true')
            return '\n'.join(lines)
        finally:
            node.destroy_node()


def _type_name(cls: type) -> str:
    """``std_msgs.msg._float64.Float64`` -> ``std_msgs/msg/Float64``."""
    package = cls.__module__.split('.')[0]
    kind = cls.__module__.split('.')[1]
    return f'{package}/{kind}/{cls.__name__}'


def build(stop: threading.Event) -> OpeningNode:
    """The node, watching ``stop`` while it starts (:class:`StartInterrupted`)."""
    return OpeningNode(stop=stop)


#: The executable, for :func:`parafoil_sim.ros_runner.run`: numba's start-up before the context
#: (not in the first deploy or tick); an active drop is ended with phase ``aborted`` at the
#: end (:meth:`OpeningNode.stop_drop`). The executor is rclpy's EventsExecutor (C++) where
#: the distribution has it: at 1000 Hz it costs about half the CPU per tick of the
#: SingleThreadedExecutor (bench/bench_node.py, docs/node.md).
PROGRAM = Program(
    PROG,
    build=build,
    help_text=describe,
    prepare=warm_up,
    end=lambda node, failure: node.stop_drop(),
)


def main(args: Optional[list[str]] = None) -> int:
    """Run the node until SIGINT or SIGTERM; exit status 0 (2 for bad input at start)."""
    return run(PROGRAM, args)
