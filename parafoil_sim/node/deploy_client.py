"""``deploy``: set the deployment parameters of ``opening_node`` and start a drop.

Sends every option given and the deploy in one call of the node's ``deploy_with_parameters``
service (:mod:`parafoil_sim.node.services`): the node sets them all and starts the drop in one
callback, or refuses and changes nothing. Options left out keep the node's current values;
``--defaults`` first puts every model input back to its default. With ``--wait`` it follows
the node's ``phase`` topic to the end of the drop and prints the largest opening force it
received and, when the drop landed, the landing summary the node sent on ``landing`` (time,
position, speeds, heading and, with a target, the miss distance and its bearing).
``--abort`` ends the active drop instead.

What a refusal leaves behind: nothing, even when many commands run at once: a value outside
its bound is refused here, before the node is asked (exit 2, the model's message), and a
deploy the node refuses (a drop is active) has set nothing.

Exit status (:class:`parafoil_sim.cli.ExitStatus`): 0 deployed (with ``--wait``: and ended in
``idle`` or ``landed``) or aborted; 1 refused by the node (the reason on stderr) or, with
``--wait``, the drop was aborted; 2 bad command line, or ``--node`` names another node of the
namespace than the one serving its deploy; 3 no node, or it did not answer within
``--timeout-s``; 130 interrupted (SIGINT or SIGTERM).
"""

import argparse
import os
import sys
import threading
import time
from typing import Callable, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.exceptions import NameValidationException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_node_name import validate_node_name
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from parafoil_sim import topics
from parafoil_sim.cli import ExitStatus, OneLineParser, option_name, UsageError
from parafoil_sim.model.input_specs import DESCENT_MODELS
from parafoil_sim.model.parameters import INPUT_SPECS, InputError, InputSpec
from parafoil_sim.node.drop_settings import DESCENT_MODEL, FINAL_PHASES, IDLE, LANDED
from parafoil_sim.node.parameters import NUMERIC_SPECS
from parafoil_sim.node.services import ABORT, DEPLOY_WITH_PARAMETERS, service_qos
from parafoil_sim.ros_compat import (
    ensure_environment,
    fast_executor,
    own_arguments,
    publisher_count,
    ros_context,
)
from parafoil_sim.ros_runner import stop_signals
from parafoil_sim.sensors.landing import LandingSummary
from parafoil_sim.sensors.settings import check_target_value, TARGET_SPECS

DEFAULT_NODE = 'parafoil_opening'
DEFAULT_TIMEOUT_S = 10.0
#: Longest ``--timeout-s``, s (a day). rclpy turns a wait into integer nanoseconds, which
#: overflow past 292 years; a wait longer than a day is a typo, not a plan.
MAX_TIMEOUT_S = 86400.0
#: How long to keep spinning for matches and messages still in flight, s.
DRAIN_S = 0.2
#: Longest single wait of a spin loop, s: how soon a signal is seen.
SPIN_S = 0.05
#: Messages of ``opening_force`` the subscription holds before the oldest is dropped: 10 s of
#: a drop at 1000 Hz, so a client that falls behind for a moment catches up (the node's writer
#: keeps 10).
FORCE_HISTORY_DEPTH = 10000


class DeployError(Exception):
    """The node refused (exit 1), is not an opening_node (2) or did not answer (3)."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived while the command waited (exit 130)."""


def node_name(text: str) -> str:
    """Argument type of ``--node``: a node name ROS accepts, absolute or relative.

    ``/parafoil/parafoil_opening``, ``parafoil_opening``; anything else (``/para-foil/x``,
    ``'/a b/c'``, ``''``, ``/``) is refused with ROS's reason.
    """
    name = text.rstrip('/') if text != '/' else text
    head, _, base = name.rpartition('/')
    namespace = '/' + head.lstrip('/') if head else '/'
    try:
        if not base or base == '/':
            raise argparse.ArgumentTypeError(f'{text!r} is not a node name')
        validate_node_name(base)
        validate_namespace(namespace)
    except NameValidationException as error:
        reason = str(error).splitlines()[0].split(': ', 1)[-1].rstrip(':')
        raise argparse.ArgumentTypeError(f'{text!r} is not a valid node name: {reason}') from None
    return name


def timeout(text: str) -> float:
    """Argument type of ``--timeout-s``: a finite number of seconds in (0, a day]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not (0.0 < value <= MAX_TIMEOUT_S):  # also refuses NaN
        raise argparse.ArgumentTypeError(
            f'{text} s is outside (0, {MAX_TIMEOUT_S:g}] s (at most a day)'
        )
    return value


def number_type(
    spec: InputSpec, check: Callable[[InputSpec, float], float]
) -> Callable[[str], float]:
    """Argument type of one option of ``spec``: a number ``check(spec, value)`` accepts.

    Anything else is refused with the check's message (an :class:`InputError`) or as not a
    number.
    """

    def parse(text: str) -> float:
        try:
            return check(spec, float(text))
        except ValueError as error:  # InputError is one
            message = str(error) if isinstance(error, InputError) else f'{text!r} is not a number'
            raise argparse.ArgumentTypeError(message) from None

    parse.__name__ = spec.name
    return parse


def checked(spec: InputSpec) -> Callable[[str], float]:
    """Argument type of one option: a number within the bound of ``spec`` (the model's check)."""
    return number_type(spec, InputSpec.check)


def target_coordinate(spec: InputSpec) -> Callable[[str], float]:
    """Argument type of a target option: ``nan`` (no target) or a number within its bound."""
    return number_type(spec, check_target_value)


def build_parser() -> argparse.ArgumentParser:
    """Return the parser: one option per numeric node parameter, plus the client's own."""
    parser = OneLineParser(
        prog='deploy',
        description='Set deployment parameters of opening_node in one atomic call and start a'
        " drop. Options left out keep the node's current values (those of an earlier deploy"
        ' or parameter set), not the defaults: use --defaults for those. A refused command'
        ' leaves every parameter as it was.',
        epilog='Exit status: 0 deployed (with --wait: and ended idle or landed) or aborted;'
        ' 1 refused by the node or, with --wait, the drop was aborted; 2 bad option, or'
        ' --node names another node than the one serving the deploy; 3 no node, or no answer'
        ' within --timeout-s; 130 interrupted (SIGINT, SIGTERM).',
    )
    # One option per numeric parameter; a target coordinate also takes nan (no target).
    for specs, argument_type, also in (
        (NUMERIC_SPECS, checked, ''),
        (TARGET_SPECS, target_coordinate, ' or nan; set both'),
    ):
        for spec in specs:
            parser.add_argument(
                option_name(spec.name),
                dest=spec.name,
                type=argument_type(spec),
                metavar='X',
                help=f'{spec.description}, {spec.unit_label}, allowed'
                f' {spec.with_unit(spec.bound_text())}{also}',
            )
    parser.add_argument(
        option_name(DESCENT_MODEL),
        dest=DESCENT_MODEL,
        choices=DESCENT_MODELS,
        help='the descent after full opening (a node setting, kept by --defaults)',
    )
    parser.add_argument(
        '--defaults',
        action='store_true',
        help='first put every model input back to its default (the node settings keep theirs)',
    )
    parser.add_argument(
        '--abort',
        action='store_true',
        help='end the active drop instead of deploying (no other option but --node, --timeout-s)',
    )
    parser.add_argument(
        '--node',
        default=DEFAULT_NODE,
        type=node_name,
        help='name of the opening node, e.g. /parafoil/parafoil_opening (default: %(default)s)',
    )
    parser.add_argument(
        '--wait',
        action='store_true',
        help='follow the drop to its end, print the largest force and the landing summary',
    )
    parser.add_argument(
        '--timeout-s',
        type=timeout,
        default=DEFAULT_TIMEOUT_S,
        metavar='X',
        help='longest wait for any answer from the node, s, (0, 86400] (default: %(default)s)',
    )
    return parser


def node_namespace_of(node_name: str) -> str:
    """Prefix of the node's topics and services: ``/parafoil/parafoil_opening`` -> ``/parafoil/``.

    A relative node name gives a relative prefix (empty for a bare name), resolved in the
    client's own namespace, as the node's services are.
    """
    head, _, _ = node_name.rstrip('/').rpartition('/')
    if not head:
        return '/' if node_name.startswith('/') else ''
    return head + '/'


class DeployClient(Node):
    """Talks to one opening node: the deploy and abort services, phase and force topics.

    Every wait is a loop of short spins that ends at a deadline or when ``stop`` is set
    (SIGINT, SIGTERM), which raises :class:`Interrupted`.
    """

    def __init__(self, target: str, timeout_s: float, stop: threading.Event) -> None:
        super().__init__(f'deploy_client_{os.getpid()}')
        self.target = target.rstrip('/')
        self.timeout_s = timeout_s
        self._stop = stop
        # The EventsExecutor where there is one: it keeps up with opening_force at 1000 Hz.
        self._executor = fast_executor()
        self._executor.add_node(self)
        self.phases: list[str] = []
        self.forces: list[float] = []
        self.landings: list[LandingSummary] = []

    def close(self) -> None:
        """Shut the executor down and destroy the node."""
        self._executor.shutdown()
        self.destroy_node()

    def _spin(self, timeout_s: float = SPIN_S) -> None:
        if self._stop.is_set():
            raise Interrupted()
        self._executor.spin_once(timeout_sec=timeout_s)

    def _wait_for(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until ``done()`` or ``timeout_s`` passes; return ``done()``."""
        deadline = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() >= deadline:
                return False
            self._spin()
        return True

    def _call(self, srv_type, name: str, request):
        """Call the node's service once it can answer us; the reply.

        ``wait_for_service`` sees only our side: our request writer and response reader
        matched. The node's response writer matches our reader when the node has read our
        announcement of it, and a reply sent before that is dropped (Fast DDS waits 100 ms,
        then logs "client will not receive response"): the request acted on, the reply lost.
        With 16 deploy commands starting on two cores that happened in CI. So the call also
        waits for the node's latched ``phase`` on a subscription made after the client: the
        node's participant reads our reader announcements in order, so the phase it sends us
        shows it has matched the response reader before.
        """
        client = self.create_client(srv_type, name, qos_profile=service_qos())
        seen: list[str] = []
        witness = self.create_subscription(
            String,
            node_namespace_of(self.target) + topics.PHASE.name,
            lambda msg: seen.append(msg.data),
            topics.qos_profile(topics.PHASE.qos),
        )
        full_name = self.resolve_service_name(name)  # srv_name is the name as given
        try:
            if not self._wait_for(
                lambda: self._served(client, full_name) and bool(seen), self.timeout_s
            ):
                served = client.service_is_ready()
                raise self._unreachable(f'topic {witness.topic_name}' if served else full_name)
        finally:
            self.destroy_subscription(witness)
        future = client.call_async(request)
        if not self._wait_for(future.done, self.timeout_s):
            raise DeployError(
                f'unreachable: {full_name} did not reply within {self.timeout_s:g} s; the'
                ' request was sent, so the node may have acted on it (see its phase topic)',
                ExitStatus.UNREACHABLE,
            )
        return future.result()

    def _served(self, client, service: str) -> bool:
        """True when the target node itself serves ``service``.

        The services are named in the node's namespace, so another node of that namespace
        (``--node /parafoil/recorder`` beside ``/parafoil/parafoil_opening``) must not pass
        for the opening node: once the graph shows the service offered by a node that is
        not the target, the command is refused (exit 2).
        """
        if not client.service_is_ready():
            return False
        wanted = self.resolved_target()
        offering = self._offering(service)
        if wanted in offering:
            return True
        if offering:
            raise DeployError(
                f'node {wanted} is not an opening_node: {service} is served by'
                f' {sorted(offering)[0]} (--node {sorted(offering)[0]}?)',
                ExitStatus.BAD_INPUT,
            )
        return False  # the server matched before the graph shows whose it is

    def _offering(self, service: str) -> set[str]:
        """Fully qualified names of the nodes the graph shows serving ``service``."""
        found = set()
        for name, namespace in self.get_node_names_and_namespaces():
            try:
                offered = self.get_service_names_and_types_by_node(name, namespace)
            except Exception:  # the node left meanwhile; rclpy's error differs by distro
                continue
            if any(s == service for s, _ in offered):
                found.add(namespace.rstrip('/') + '/' + name)
        return found

    def _unreachable(self, what: str) -> DeployError:
        """Why ``what`` was not found: no node of that name at all, or the node lacks it."""
        wanted = self.resolved_target()
        present = {
            (namespace.rstrip('/') + '/' + name)
            for name, namespace in self.get_node_names_and_namespaces()
        }
        domain = os.environ.get('ROS_DOMAIN_ID', '0')
        if wanted not in present:
            return DeployError(
                f'unreachable: no node {wanted} on the graph (ROS_DOMAIN_ID {domain}) within'
                f' {self.timeout_s:g} s; is opening_node running? (no {what})',
                ExitStatus.UNREACHABLE,
            )
        return DeployError(
            f'unreachable: node {wanted} has no {what} within {self.timeout_s:g} s (not an'
            ' opening_node, or one still starting)',
            ExitStatus.UNREACHABLE,
        )

    def resolved_target(self) -> str:
        """The fully qualified name of the target node (a relative name is in our namespace)."""
        if self.target.startswith('/'):
            return self.target
        return self.get_namespace().rstrip('/') + '/' + self.target

    def subscribe(self) -> None:
        """Follow ``phase`` and ``opening_force``; wait for the node's current (latched) phase."""
        prefix = node_namespace_of(self.target)
        phase_qos = QoSProfile(
            depth=10,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.create_subscription(String, prefix + 'phase', self._on_phase, phase_qos)
        # volatile: only a landing published after this subscription matched, this drop's
        landing = topics.LANDING
        landings = self.create_subscription(
            DiagnosticArray,
            prefix + landing.name,
            self._on_landing,
            topics.qos_profile(landing.qos),
        )
        force = self.create_subscription(
            Float64,
            prefix + 'opening_force',
            self._on_force,
            QoSProfile(depth=FORCE_HISTORY_DEPTH),
        )
        if not self._wait_for(
            lambda: (
                bool(self.phases)
                and publisher_count(self, force) > 0
                and publisher_count(self, landings) > 0
            ),
            self.timeout_s,
        ):
            raise self._unreachable(f'topic {prefix}phase')
        self._drain()  # the node's side of the force subscription may match a moment later
        self.phases.clear()
        self.landings.clear()

    def deploy(self, values: dict[str, float | str]) -> str:
        """Set ``values`` and deploy in one call; return the reply or raise :class:`DeployError`.

        The node sets every value (a float a double parameter, a str a string one) and starts
        the drop, or refuses and changes nothing.
        """
        request = SetParametersAtomically.Request(
            parameters=[
                Parameter(name=name, value=parameter_value(v)) for name, v in values.items()
            ]
        )
        name = node_namespace_of(self.target) + DEPLOY_WITH_PARAMETERS
        result = self._call(SetParametersAtomically, name, request).result
        if not result.successful:
            raise DeployError(f'{result.reason}; parameters left as they were', ExitStatus.FAILED)
        return result.reason

    def abort(self) -> str:
        """Call ``abort``; return the reply or raise :class:`DeployError`."""
        name = node_namespace_of(self.target) + ABORT  # relative to the node's namespace
        response = self._call(Trigger, name, Trigger.Request())
        if not response.success:
            raise DeployError(response.message, ExitStatus.FAILED)
        return response.message

    def follow(self) -> str:
        """Spin until the drop reaches a final phase; return that phase.

        The latched phase from before the deploy was read and dropped by :meth:`subscribe`,
        so the first final phase that arrives is the end of this drop.
        """
        last_message = time.monotonic()
        counts = (0, 0)
        while True:
            for phase in self.phases:
                if phase in FINAL_PHASES:
                    self._drain()
                    return phase
            self._spin()
            now = time.monotonic()
            if (len(self.phases), len(self.forces)) != counts:
                counts, last_message = (len(self.phases), len(self.forces)), now
            elif now - last_message > self.timeout_s:
                raise DeployError(
                    f'unreachable: no message from the drop for {self.timeout_s:g} s',
                    ExitStatus.UNREACHABLE,
                )

    def landing(self) -> Optional[LandingSummary]:
        """The landing summary of a drop that ended ``landed``, waited for up to the timeout.

        The node sends it just before the phase, on another topic: it may arrive a little
        later. None if it does not come.
        """
        self._wait_for(lambda: bool(self.landings), self.timeout_s)
        return self.landings[-1] if self.landings else None

    def _drain(self) -> None:
        end = time.monotonic() + DRAIN_S
        while time.monotonic() < end:
            self._spin(0.02)

    def _on_phase(self, msg: String) -> None:
        self.phases.append(msg.data)

    def _on_force(self, msg: Float64) -> None:
        self.forces.append(msg.data)

    def _on_landing(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            try:
                summary = LandingSummary.from_key_values(
                    (kv.key, kv.value) for kv in status.values
                )
            except ValueError:
                continue  # not a landing summary
            self.landings.append(summary)


def parameter_value(value: float | str) -> ParameterValue:
    """The message of one parameter value: a string for a str, a double otherwise."""
    if isinstance(value, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


def requested_values(options: argparse.Namespace) -> dict[str, float | str]:
    """The parameters the command sets: the defaults with ``--defaults``, then the options."""
    values: dict[str, float | str] = (
        {s.name: float(s.default) for s in INPUT_SPECS} if options.defaults else {}
    )
    for spec in (*NUMERIC_SPECS, *TARGET_SPECS):
        value = getattr(options, spec.name)
        if value is not None:
            values[spec.name] = value
    if options.descent_model is not None:
        values[DESCENT_MODEL] = options.descent_model
    return values


def run(options: argparse.Namespace, stop: threading.Event) -> int:
    """Deploy with the options (or abort), with ``--wait`` follow the drop; the exit status."""
    client = DeployClient(options.node, options.timeout_s, stop)
    try:
        if options.abort:
            print(client.abort(), flush=True)
            return ExitStatus.OK
        if options.wait:
            client.subscribe()
        print(client.deploy(requested_values(options)), flush=True)
        if not options.wait:
            return ExitStatus.OK
        phase = client.follow()
        largest = max(client.forces, default=float('nan'))
        print(
            f'drop ended: {phase}; largest opening force seen {largest:.1f} N'
            f' in {len(client.forces)} messages',
            flush=True,
        )
        if phase == LANDED:
            summary = client.landing()
            text = summary.text() if summary is not None else 'no landing summary received'
            print(f'landing: {text}', flush=True)
        return ExitStatus.OK if phase in (IDLE, LANDED) else ExitStatus.FAILED
    except DeployError as error:
        print(f'deploy: {error}', file=sys.stderr, flush=True)
        return error.status
    finally:
        client.close()


def main(args: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``deploy`` executable."""
    argv = list(sys.argv if args is None else args)
    parser = build_parser()
    try:
        options = parser.parse_args(own_arguments(argv))
    except UsageError as error:
        parser.error(str(error))
    if options.abort and (options.wait or options.defaults or requested_values(options)):
        parser.error('--abort takes no parameter option, --defaults or --wait')
    # SIGINT and SIGTERM only set a flag that every wait checks (rclpy's own handlers would
    # shut the context down under a wait, with an RCLError traceback): the runner's signals.
    with stop_signals() as stop:
        try:
            ensure_environment()
            with ros_context(argv, signal_handler_options=SignalHandlerOptions.NO):
                return run(options, stop)
        except UsageError as error:
            parser.error(str(error))
        except (Interrupted, KeyboardInterrupt):
            print('deploy: interrupted', file=sys.stderr, flush=True)
            return ExitStatus.INTERRUPTED
