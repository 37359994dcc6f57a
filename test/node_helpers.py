"""Helpers for the out-of-process tests of opening_node and deploy (no tests in here).

:class:`NodeProcess` starts the installed ``opening_node`` and always stops it;
:class:`Graph` is the test's own rclpy context and node, with every wait bounded;
:func:`node_and_graph` makes a test module's ``node`` and ``graph`` fixtures from both.
"""

import array
from contextlib import contextmanager
import math
import os
from pathlib import Path
import signal
import subprocess
import tempfile
import time
from typing import Any, Callable, Iterator, Optional

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter as RclpyParameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from parafoil_sim.topics import STATE_TOPICS

FLOAT_TOPICS = tuple(t.name for t in STATE_TOPICS if t.type_name == 'std_msgs/msg/Float64')
PHASE_QOS = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
DATA_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: How closely a published tick follows the offline trajectory on the validation case
#: (docs/node.md): speed, altitude and force within 1e-8 relative, the path angle within 2e-8
#: (measured over 300 random tick sequences at real_time_factor 5: 1.5e-9, 3e-11, 1.2e-9 and
#: 9.2e-9): the stepper's own error at the node's steps (5 ms opening, 20 ms glide).
PUBLISHED_REL = 1e-8
PUBLISHED_ANGLE_REL = 2e-8


#: The suite's ``twin_watch_s``: every test starts its node in a namespace of its own, so no
#: twin can be there to find, and the default watch (5 s) would only add 5 s to each of the
#: suite's starts. The guard's own tests (test_one_node_per_namespace.py, a signal during the
#: start) and the starts "with nothing set" or from the shipped params file keep the default
#: (``twin_watch_s=None``).
SUITE_TWIN_WATCH_S = 0.0


class NodeProcess:
    """The installed ``opening_node`` as a child process, its output in files.

    ``twin_watch_s`` is passed as ``-p twin_watch_s:=...`` (None: not passed, the node's
    default).
    """

    def __init__(
        self,
        venv_bin: str,
        log_dir: Path,
        *ros_args: str,
        twin_watch_s: Optional[float] = SUITE_TWIN_WATCH_S,
    ) -> None:
        self.stdout_path = log_dir / 'opening_node.out'
        self.stderr_path = log_dir / 'opening_node.err'
        command = [os.path.join(venv_bin, 'opening_node')]
        if twin_watch_s is not None:
            ros_args = (*ros_args, '-p', f'twin_watch_s:={twin_watch_s!r}')
        if ros_args:
            command += ['--ros-args', *ros_args]
        with open(self.stdout_path, 'wb') as out, open(self.stderr_path, 'wb') as err:
            self.process = subprocess.Popen(command, stdout=out, stderr=err)

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors='replace')

    def output(self) -> str:
        return self.stdout_path.read_text(errors='replace') + self.stderr()

    def alive(self) -> bool:
        return self.process.poll() is None

    def wait_ready(self, timeout_s: float = 90.0) -> None:
        """Wait until the node logs ``ready:``: its start takes over 10 s on a loaded machine."""
        deadline = time.monotonic() + timeout_s
        while 'ready:' not in self.output():
            assert self.alive(), self.output()
            assert time.monotonic() < deadline, self.output()
            time.sleep(0.05)  # a poll of the log file, not a wait for a condition

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 10.0) -> Optional[int]:
        """Send ``sig`` and wait; kill if it does not exit. Return the exit status."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5.0)
                return None
        return self.process.returncode


@contextmanager
def node_in(venv_bin: str, log_dir: Path, ns: str, stop: int) -> Iterator[NodeProcess]:
    """An installed opening_node in ``ns``; stopped with ``stop``, it must exit 0, cleanly."""
    process = NodeProcess(venv_bin, log_dir, '-r', f'__ns:={ns}')
    yield process
    assert process.stop(stop) == 0, process.output()
    assert 'Traceback' not in process.stderr()


def run_deploy(venv_bin: str, *args: str, timeout_s: float = 20.0) -> subprocess.CompletedProcess:
    """Run the installed ``deploy`` executable to completion."""
    return subprocess.run(
        [os.path.join(venv_bin, 'deploy'), *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )


class DeployCommand:
    """The installed ``deploy`` started in the background, its output going to files.

    Files, not pipes: a pipe nobody reads while the test spins fills (64 KiB) and blocks the
    command at its next write, a command that never returns. Python's fault handler is on,
    so :meth:`stacks` can show what a command still running past its bound is doing.
    """

    def __init__(self, venv_bin: str, *args: str) -> None:
        self._out = tempfile.TemporaryFile('w+')
        self._err = tempfile.TemporaryFile('w+')
        self.process = subprocess.Popen(
            [os.path.join(venv_bin, 'deploy'), *args],
            stdout=self._out,
            stderr=self._err,
            text=True,
            env={**os.environ, 'PYTHONFAULTHANDLER': '1'},
        )
        self.args, self.pid = self.process.args, self.process.pid

    @property
    def returncode(self) -> Optional[int]:
        return self.process.returncode

    def poll(self) -> Optional[int]:
        return self.process.poll()

    def send_signal(self, sig: int) -> None:
        self.process.send_signal(sig)

    def kill(self) -> None:
        self.process.kill()

    def communicate(self, timeout: float) -> tuple[str, str]:
        """Wait for the end (``subprocess.TimeoutExpired`` past ``timeout`` s); its output."""
        self.process.wait(timeout=timeout)
        return tuple(self._read(f) for f in (self._out, self._err))

    @staticmethod
    def _read(file) -> str:
        file.seek(0)
        return file.read()

    def stacks(self) -> str:
        """What the command is doing: SIGABRT, and the fault handler prints every thread's
        stack to stderr before the process dies."""
        self.send_signal(signal.SIGABRT)
        try:
            _, err = self.communicate(timeout=10.0)
        except subprocess.TimeoutExpired:
            self.kill()
            return f'pid {self.pid}: no stack within 10 s of SIGABRT'
        return f'pid {self.pid} {self.args[1:]}:\n{err}'


def start_deploy(venv_bin: str, *args: str) -> DeployCommand:
    """Start the installed ``deploy`` executable without waiting."""
    return DeployCommand(venv_bin, *args)


def deploy_while_spinning(graph: 'Graph', venv_bin: str, *args: str, timeout_s: float = 30.0):
    """Run ``deploy`` to completion while ``graph`` keeps receiving (nothing is dropped).

    The node's writers keep the last 10 samples: a test that does not spin while a drop runs
    loses the start of it. Returns a CompletedProcess.
    """
    client = start_deploy(venv_bin, *args)
    try:
        finished = graph.spin_until(lambda: client.poll() is not None, timeout_s)
        out, err = client.communicate(timeout=5.0)
    finally:
        client.kill()
    assert finished, f'deploy {args} did not return'
    return subprocess.CompletedProcess(client.args, client.returncode, out, err)


class Recording:
    """Everything received on the node's topics, in arrival order."""

    def __init__(self) -> None:
        self.floats: dict[str, list[float]] = {name: [] for name in FLOAT_TOPICS}
        self.odometry: list[Odometry] = []
        self.phases: list[str] = []
        self.clock_ns: list[int] = []

    def _lists(self) -> tuple[list, ...]:
        return (*self.floats.values(), self.odometry, self.phases, self.clock_ns)

    def clear(self) -> None:
        """Empty every list in place (the subscriptions hold them)."""
        for values in self._lists():
            values.clear()

    def received(self) -> int:
        """How many messages of every topic the recording holds."""
        return sum(len(values) for values in self._lists())

    def complete(self) -> bool:
        """Every float topic holds one message per odometry message (more than one).

        Every tick publishes odometry and the float topics together, then a drop's end its
        phase: the phase may arrive before the last tick's floats (other topics).
        """
        counts = {len(values) for values in self.floats.values()}
        return counts == {len(self.odometry)} and len(self.odometry) > 1

    def paired(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The simulated time of each tick and each float topic's values, tick by tick.

        The odometry stamp is the deploy epoch plus the simulated time and a drop's first
        message is its state at t = 0, so ``stamp_i - stamp_0`` is the time of tick i; the
        i-th message of every topic belongs to tick i.
        """
        assert self.complete(), {k: len(v) for k, v in self.floats.items()}
        stamps = np.array([stamp_ns(m.header.stamp) for m in self.odometry])
        return (stamps - stamps[0]) * 1e-9, {k: np.array(v) for k, v in self.floats.items()}


def stamp_ns(stamp: Any) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def comparable(value: Any) -> Any:
    """A parameter value that compares as the declared default does.

    A NaN (the landing target's "none") becomes ``math.nan`` itself, the object of the
    declarations, so that equal readings compare equal (a dict compares identical objects as
    equal); a double array (rclpy's ``array('d')``) becomes a list.
    """
    if isinstance(value, float) and math.isnan(value):
        return math.nan
    if isinstance(value, array.array):
        return list(value)
    return value


class Graph:
    """The test's own ROS context: one node, one executor, bounded waits."""

    def __init__(self, name: str = 'node_test') -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f'{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.recording = Recording()
        self._clients: dict = {}

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def settle(self, quiet_s: float = 0.2, timeout_s: float = 10.0) -> bool:
        """Spin until nothing has arrived for ``quiet_s``; False if that took ``timeout_s``.

        A drop's last messages may arrive after its final phase (other topics; a loaded
        machine delivers them late): a test that clears the recording for the next drop
        settles first, or they land in that drop's.
        """
        received = self.recording.received
        end = time.monotonic() + timeout_s
        count, since = received(), time.monotonic()
        while (now := time.monotonic()) - since < quiet_s:
            if now > end:
                return False
            self.executor.spin_once(timeout_sec=0.01)
            if received() != count:
                count, since = received(), time.monotonic()
        return True

    def call(self, srv_type, name: str, request=None, timeout_s: float = 10.0):
        """Call service ``name`` and wait for its reply.

        One client a service for the graph's life: a new client is matched with the server
        anew by discovery, tens of milliseconds a call where a test makes hundreds.
        """
        client = self._clients.get((srv_type, name))
        if client is None:
            client = self._clients[(srv_type, name)] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout_s), f'no service {name}'
        future = client.call_async(srv_type.Request() if request is None else request)
        reply = self.answer(future, timeout_s)
        assert reply is not None, f'{name} did not reply within {timeout_s} s'
        return reply

    def answer(self, future, timeout_s: float):
        """The result of ``future`` (a service call's), spinning until it is done; None if it
        is not within ``timeout_s``.

        Not the executor's ``spin_until_future_complete``: that adds a done callback to the
        future at each of its turns and runs a task for each, and a reply that took 25 ms took
        500 turns, a core's worth of Python beside the node the test waits on (the 293 calls of
        test_node_refusals' non-atomic case: 9.1 s, now 1.1 s).
        """
        self.spin_until(future.done, timeout_s)
        return future.result() if future.done() else None

    def trigger(self, name: str, timeout_s: float = 10.0) -> Trigger.Response:
        return self.call(Trigger, name, timeout_s=timeout_s)

    def set_parameters(self, node: str, atomically: bool = True, **values: Any):
        """Set parameters of ``node``; return the result(s) of the service."""
        parameters = [
            RclpyParameter(name, value=value).to_parameter_msg() for name, value in values.items()
        ]
        if atomically:
            request = SetParametersAtomically.Request(parameters=parameters)
            return self.call(SetParametersAtomically, f'{node}/set_parameters_atomically', request)
        request = SetParameters.Request(parameters=parameters)
        return self.call(SetParameters, f'{node}/set_parameters', request).results

    def set_raw(self, node: str, name: str, value: ParameterValue):
        request = SetParametersAtomically.Request(parameters=[Parameter(name=name, value=value)])
        return self.call(SetParametersAtomically, f'{node}/set_parameters_atomically', request)

    def get_parameters(self, node: str, *names: str) -> dict[str, Any]:
        request = GetParameters.Request(names=list(names))
        values = self.call(GetParameters, f'{node}/get_parameters', request).values
        result = {
            name: RclpyParameter.from_parameter_msg(Parameter(name=name, value=value)).value
            for name, value in zip(names, values, strict=True)
        }
        return {name: comparable(value) for name, value in result.items()}

    def subscribe(self, namespace: str, clock: bool = False) -> Recording:
        """Subscribe to the five topics of the node in ``namespace`` (and /clock).

        ``phase`` is subscribed last, on purpose: see :meth:`wait_matched`.
        """
        rec = self.recording
        for name in FLOAT_TOPICS:
            self.node.create_subscription(
                Float64,
                f'{namespace}/{name}',
                lambda m, n=name: rec.floats[n].append(m.data),
                DATA_QOS,
            )
        self.node.create_subscription(
            Odometry, f'{namespace}/odometry', rec.odometry.append, DATA_QOS
        )
        if clock:
            self.node.create_subscription(
                Clock, '/clock', lambda m: rec.clock_ns.append(stamp_ns(m.clock)), DATA_QOS
            )
        self.node.create_subscription(
            String, f'{namespace}/phase', lambda m: rec.phases.append(m.data), PHASE_QOS
        )
        return rec

    def wait_matched(self, timeout_s: float = 10.0) -> None:
        """Wait until both sides of every subscription are matched, as conditions.

        Our side: each subscription counts a publisher. The node's side: its ``phase``
        publisher (transient local) has delivered the current phase to us, so it has matched
        our ``phase`` reader, which was created last; discovery announces our readers in
        creation order on a reliable channel, so the node has matched the others before it.
        """
        subs = [s for s in self.node.subscriptions if s.topic_name != '/clock']
        rec = self.recording
        ok = self.spin_until(
            lambda: all(s.get_publisher_count() > 0 for s in subs) and rec.phases, timeout_s
        )
        assert ok, "the node's publishers were not discovered, or no latched phase arrived"


@contextmanager
def watching(ns: str, name: str, clock: bool = False) -> Iterator[Graph]:
    """A test graph subscribed to the node's topics in ``ns``, matched before use."""
    graph = Graph(name)
    graph.subscribe(ns, clock=clock)
    graph.wait_matched()
    yield graph
    graph.close()


def node_and_graph(ns: str, name: str, stop: int = signal.SIGINT, clock: bool = False):
    """A test module's fixtures ``node`` and ``graph``, both module-scoped.

    ``node``: the installed opening_node in ``ns`` (logs under a temporary folder ``name``),
    stopped with ``stop`` at the end of the module, which it must survive cleanly (exit 0, no
    traceback). ``graph``: a test graph subscribed to its topics (and /clock with ``clock``),
    matched before use. In a test module: ``node, graph = node_and_graph(NS, 'live')``.
    """

    @pytest.fixture(scope='module')
    def node(venv_bin, tmp_path_factory):
        with node_in(venv_bin, tmp_path_factory.mktemp(name), ns, stop) as process:
            process.wait_ready()  # its services are there from its ready line on
            yield process

    @pytest.fixture(scope='module')
    def graph(node):
        with watching(ns, f'{name}_test', clock=clock) as graph:
            yield graph

    return node, graph
