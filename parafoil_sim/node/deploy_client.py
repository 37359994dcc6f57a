"""``deploy``: set the deployment parameters of ``opening_node`` and start a drop.

Sets every option given in one ``set_parameters_atomically`` call (all or none apply), calls
the ``deploy`` service and prints its reply. With ``--wait`` it follows the node's ``phase``
topic to the end of the drop and prints the largest opening force it received.

Exit status: 0 deployed (with ``--wait``: and ended in ``idle`` or ``landed``); 1 refused by
the node (the reason on stderr) or, with ``--wait``, the drop was aborted; 2 bad command line;
3 the node did not answer within ``--timeout-s``.
"""

import argparse
import os
import sys
import time
from typing import Optional, Sequence

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from parafoil_sim.node.drop_session import FINAL_PHASES, IDLE, LANDED
from parafoil_sim.node.parameters import NUMERIC_SPECS
from parafoil_sim.ros_compat import ensure_ament_prefix, publisher_count, ros_context

EXIT_OK = 0
EXIT_REFUSED = 1
EXIT_UNREACHABLE = 3
DEFAULT_NODE = 'parafoil_opening'
DEFAULT_TIMEOUT_S = 10.0
#: How long to keep spinning for matches and messages still in flight, s.
DRAIN_S = 0.2


class DeployError(Exception):
    """The node refused (exit 1) or did not answer (exit 3)."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


def option_name(parameter: str) -> str:
    """Return the command-line option of a parameter: ``load_mass_kg`` -> ``--load-mass-kg``."""
    return '--' + parameter.replace('_', '-')


def build_parser() -> argparse.ArgumentParser:
    """Return the parser: one option per numeric node parameter, plus the client's own."""
    parser = argparse.ArgumentParser(
        prog='deploy',
        description='Set deployment parameters of opening_node atomically and start a drop.',
    )
    for spec in NUMERIC_SPECS:
        parser.add_argument(
            option_name(spec.name),
            dest=spec.name,
            type=float,
            metavar='X',
            help=f'{spec.description}, {spec.unit}, allowed {spec.bound_text()}',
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
            raise DeployError(
                f'unreachable: no service {client.srv_name} within {self.timeout_s:g} s',
                EXIT_UNREACHABLE,
            )
        future = client.call_async(request)
        self._executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        if not future.done():
            raise DeployError(
                f'unreachable: {client.srv_name} did not reply within {self.timeout_s:g} s',
                EXIT_UNREACHABLE,
            )
        return future.result()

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
            raise DeployError(f'refused: {result.reason}', EXIT_REFUSED)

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
                    f'unreachable: no phase from {prefix}phase within {self.timeout_s:g} s',
                    EXIT_UNREACHABLE,
                )
            self._executor.spin_once(timeout_sec=0.05)
        self._drain()  # the node's side of the force subscription may match a moment later
        self.phases.clear()

    def deploy(self) -> str:
        """Call the deploy service; return its reply or raise :class:`DeployError`."""
        name = node_namespace_of(self.target) + 'deploy'  # relative to the node's namespace
        response = self._call(Trigger, name, Trigger.Request())
        if not response.success:
            raise DeployError(response.message, EXIT_REFUSED)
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
                    EXIT_UNREACHABLE,
                )

    def _drain(self) -> None:
        end = time.monotonic() + DRAIN_S
        while time.monotonic() < end:
            self._executor.spin_once(timeout_sec=0.02)

    def _on_phase(self, msg: String) -> None:
        self.phases.append(msg.data)

    def _on_force(self, msg: Float64) -> None:
        self.forces.append(msg.data)


def run(options: argparse.Namespace) -> int:
    """Set parameters, deploy, and with ``--wait`` follow the drop; return the exit status."""
    values = {s.name: getattr(options, s.name) for s in NUMERIC_SPECS}
    values = {name: value for name, value in values.items() if value is not None}
    client = DeployClient(options.node, options.timeout_s)
    try:
        if values:
            client.set_parameters(values)
        if options.wait:
            client.subscribe()
        print(client.deploy(), flush=True)
        if not options.wait:
            return EXIT_OK
        phase = client.follow()
        largest = max(client.forces, default=float('nan'))
        print(
            f'drop ended: {phase}; largest opening force seen {largest:.1f} N'
            f' in {len(client.forces)} messages',
            flush=True,
        )
        return EXIT_OK if phase in (IDLE, LANDED) else EXIT_REFUSED
    except DeployError as error:
        print(f'deploy: {error}', file=sys.stderr, flush=True)
        return error.status
    finally:
        client.destroy_node()


def main(args: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``deploy`` executable."""
    argv = list(sys.argv if args is None else args)
    options = build_parser().parse_args(remove_ros_args(argv)[1:])
    if not (options.timeout_s > 0.0):
        build_parser().error(f'--timeout-s must be > 0, got {options.timeout_s}')
    try:
        ensure_ament_prefix()
        with ros_context(argv):
            return run(options)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
