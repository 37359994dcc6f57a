"""``deploy``: set the deployment parameters of ``opening_node`` and start a drop.

Sets every option given in one ``set_parameters_atomically`` call (all or none apply), calls
the ``deploy`` service and prints its reply. Options left out keep the node's current values;
``--defaults`` first puts every model input back to its default. With ``--wait`` it follows
the node's ``phase`` topic to the end of the drop and prints the largest opening force it
received. ``--abort`` ends the active drop instead.

What a refusal leaves behind: nothing. A value outside its bound is refused here, before the
node is asked (exit 2, the model's message); a deploy the node refuses (a drop is active) is
followed by a second atomic call that puts back the values the command had changed.

Exit status (:class:`parafoil_sim.cli.ExitStatus`): 0 deployed (with ``--wait``: and ended in
``idle`` or ``landed``) or aborted; 1 refused by the node (the reason on stderr) or, with
``--wait``, the drop was aborted; 2 bad command line; 3 no node, or it did not answer within
``--timeout-s``; 130 interrupted.
"""

import argparse
import os
import sys
import time
from typing import Any, Callable, NoReturn, Optional, Sequence

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParametersAtomically
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from parafoil_sim.cli import ExitStatus, option_name, UsageError
from parafoil_sim.model.parameters import INPUT_SPECS, InputError, InputSpec
from parafoil_sim.node.drop_session import FINAL_PHASES, IDLE, LANDED
from parafoil_sim.node.parameters import NUMERIC_SPECS
from parafoil_sim.ros_compat import (
    ensure_environment,
    own_arguments,
    publisher_count,
    ros_context,
)

DEFAULT_NODE = 'parafoil_opening'
DEFAULT_TIMEOUT_S = 10.0
#: How long to keep spinning for matches and messages still in flight, s.
DRAIN_S = 0.2


class DeployError(Exception):
    """The node refused (exit 1) or did not answer (exit 3)."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``deploy: message`` and exit 2."""
        self.exit(ExitStatus.BAD_INPUT, f'{self.prog}: {message} (see {self.prog} --help)\n')


def checked(spec: InputSpec) -> Callable[[str], float]:
    """Argument type of one option: a number within the bound of ``spec``.

    Anything else is refused with the model's message (:meth:`InputSpec.check`).
    """

    def parse(text: str) -> float:
        try:
            return spec.check(float(text))
        except ValueError as error:  # InputError is one
            message = str(error) if isinstance(error, InputError) else f'{text!r} is not a number'
            raise argparse.ArgumentTypeError(message) from None

    parse.__name__ = spec.name
    return parse


def build_parser() -> argparse.ArgumentParser:
    """Return the parser: one option per numeric node parameter, plus the client's own."""
    parser = OneLineParser(
        prog='deploy',
        description='Set deployment parameters of opening_node in one atomic call and start a'
        " drop. Options left out keep the node's current values (those of an earlier deploy"
        ' or parameter set), not the defaults: use --defaults for those. A refused command'
        ' leaves every parameter as it was.',
        epilog='Exit status: 0 deployed (with --wait: and ended idle or landed) or aborted;'
        ' 1 refused by the node or, with --wait, the drop was aborted; 2 bad option;'
        ' 3 no node, or no answer within --timeout-s; 130 interrupted.',
    )
    for spec in NUMERIC_SPECS:
        parser.add_argument(
            option_name(spec.name),
            dest=spec.name,
            type=checked(spec),
            metavar='X',
            help=f'{spec.description}, {spec.unit_label}, allowed'
            f' {spec.with_unit(spec.bound_text())}',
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
        help='name of the opening node, e.g. /parafoil/parafoil_opening (default: %(default)s)',
    )
    parser.add_argument(
        '--wait', action='store_true', help='follow the drop to its end, print the largest force'
    )
    parser.add_argument(
        '--timeout-s',
        type=float,
        default=DEFAULT_TIMEOUT_S,
        metavar='X',
        help='longest wait for any answer from the node, s (default: %(default)s)',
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
    """Talks to one opening node: parameters, deploy service, phase and force topics."""

    def __init__(self, target: str, timeout_s: float) -> None:
        super().__init__(f'deploy_client_{os.getpid()}')
        self.target = target.rstrip('/')
        self.timeout_s = timeout_s
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self)
        self.phases: list[str] = []
        self.forces: list[float] = []

    def _call(self, srv_type, name: str, request):
        client = self.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=self.timeout_s):
            raise DeployError(self._unreachable(client.srv_name), ExitStatus.UNREACHABLE)
        future = client.call_async(request)
        self._executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        if not future.done():
            raise DeployError(
                f'unreachable: {client.srv_name} did not reply within {self.timeout_s:g} s',
                ExitStatus.UNREACHABLE,
            )
        return future.result()

    def _unreachable(self, what: str) -> str:
        """Why ``what`` was not found: no node of that name at all, or the node lacks it."""
        wanted = self.resolved_target()
        present = {
            (namespace.rstrip('/') + '/' + name)
            for name, namespace in self.get_node_names_and_namespaces()
        }
        domain = os.environ.get('ROS_DOMAIN_ID', '0')
        if wanted not in present:
            return (
                f'unreachable: no node {wanted} on the graph (ROS_DOMAIN_ID {domain}) within'
                f' {self.timeout_s:g} s; is opening_node running? (no {what})'
            )
        return f'unreachable: node {wanted} has no {what} within {self.timeout_s:g} s'

    def resolved_target(self) -> str:
        """The fully qualified name of the target node (a relative name is in our namespace)."""
        if self.target.startswith('/'):
            return self.target
        return self.get_namespace().rstrip('/') + '/' + self.target

    def get_parameters(self, names: Sequence[str]) -> dict[str, Any]:
        """Current values of the node's parameters ``names``."""
        request = GetParameters.Request(names=list(names))
        values = self._call(GetParameters, f'{self.target}/get_parameters', request).values
        return {
            name: value.double_value
            for name, value in zip(names, values, strict=True)
            if value.type == ParameterType.PARAMETER_DOUBLE
        }

    def set_parameters(self, values: dict[str, float]) -> None:
        """Set ``values`` in one atomic call; raise :class:`DeployError` if refused."""
        request = SetParametersAtomically.Request(
            parameters=[
                Parameter(
                    name=name,
                    value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value),
                )
                for name, value in values.items()
            ]
        )
        name = f'{self.target}/set_parameters_atomically'
        result = self._call(SetParametersAtomically, name, request).result
        if not result.successful:
            raise DeployError(f'refused: {result.reason}', ExitStatus.FAILED)

    def subscribe(self) -> None:
        """Follow ``phase`` and ``opening_force``; wait for the node's current (latched) phase."""
        prefix = node_namespace_of(self.target)
        phase_qos = QoSProfile(
            depth=10,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.create_subscription(String, prefix + 'phase', self._on_phase, phase_qos)
        force = self.create_subscription(
            Float64, prefix + 'opening_force', self._on_force, QoSProfile(depth=100)
        )
        deadline = time.monotonic() + self.timeout_s
        while not self.phases or publisher_count(self, force) == 0:
            if time.monotonic() > deadline:
                raise DeployError(
                    self._unreachable(f'topic {prefix}phase'), ExitStatus.UNREACHABLE
                )
            self._executor.spin_once(timeout_sec=0.05)
        self._drain()  # the node's side of the force subscription may match a moment later
        self.phases.clear()

    def trigger(self, service: str) -> str:
        """Call ``deploy`` or ``abort``; return the reply or raise :class:`DeployError`."""
        name = node_namespace_of(self.target) + service  # relative to the node's namespace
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
            self._executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if (len(self.phases), len(self.forces)) != counts:
                counts, last_message = (len(self.phases), len(self.forces)), now
            elif now - last_message > self.timeout_s:
                raise DeployError(
                    f'unreachable: no message from the drop for {self.timeout_s:g} s',
                    ExitStatus.UNREACHABLE,
                )

    def _drain(self) -> None:
        end = time.monotonic() + DRAIN_S
        while time.monotonic() < end:
            self._executor.spin_once(timeout_sec=0.02)

    def _on_phase(self, msg: String) -> None:
        self.phases.append(msg.data)

    def _on_force(self, msg: Float64) -> None:
        self.forces.append(msg.data)


def requested_values(options: argparse.Namespace) -> dict[str, float]:
    """The parameters the command sets: the defaults with ``--defaults``, then the options."""
    values = {s.name: float(s.default) for s in INPUT_SPECS} if options.defaults else {}
    for spec in NUMERIC_SPECS:
        value = getattr(options, spec.name)
        if value is not None:
            values[spec.name] = value
    return values


def run(options: argparse.Namespace) -> int:
    """Set parameters, deploy, and with ``--wait`` follow the drop; return the exit status."""
    values = requested_values(options)
    client = DeployClient(options.node, options.timeout_s)
    try:
        if options.abort:
            print(client.trigger('abort'), flush=True)
            return ExitStatus.OK
        if options.wait:
            client.subscribe()
        before = client.get_parameters(list(values)) if values else {}
        if values:
            client.set_parameters(values)
        try:
            print(client.trigger('deploy'), flush=True)
        except DeployError as refused:
            changed = {k: v for k, v in before.items() if v != values[k]}
            if changed:  # a refused deploy leaves the parameters as they were
                client.set_parameters(changed)
                refused = DeployError(f'{refused}; parameters left as they were', refused.status)
            raise refused from None
        if not options.wait:
            return ExitStatus.OK
        phase = client.follow()
        largest = max(client.forces, default=float('nan'))
        print(
            f'drop ended: {phase}; largest opening force seen {largest:.1f} N'
            f' in {len(client.forces)} messages',
            flush=True,
        )
        return ExitStatus.OK if phase in (IDLE, LANDED) else ExitStatus.FAILED
    except DeployError as error:
        print(f'deploy: {error}', file=sys.stderr, flush=True)
        return error.status
    finally:
        client.destroy_node()


def main(args: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``deploy`` executable."""
    argv = list(sys.argv if args is None else args)
    parser = build_parser()
    try:
        options = parser.parse_args(own_arguments(argv))
    except UsageError as error:
        parser.error(str(error))
    if not (options.timeout_s > 0.0):
        parser.error(f'--timeout-s must be > 0, got {options.timeout_s}')
    if options.abort and (options.wait or options.defaults or requested_values(options)):
        parser.error('--abort takes no parameter option, --defaults or --wait')
    try:
        ensure_environment()
        with ros_context(argv):
            return run(options)
    except UsageError as error:
        parser.error(str(error))
    except (KeyboardInterrupt, ExternalShutdownException):
        return ExitStatus.INTERRUPTED
