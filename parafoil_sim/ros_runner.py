"""The one runner of the ROS executables: arguments, signals, context, spin loop, exit status.

``opening_node``, ``homing_guidance``, ``live_view`` and ``recorder`` each describe
themselves as a :class:`Program` (how to build the node, what ``--help`` says, what ends it)
and call :func:`run`; ``deploy`` (a client, no node to spin) uses :func:`stop_signals`. What
they share is written here once:

- **Signals** (:func:`stop_signals`): SIGINT and SIGTERM only set a flag that the spin loop
  checks at least every :data:`SPIN_TIMEOUT_S`; the context is shut down after the loop.
  rclpy's own handlers shut it down at once, which races with a callback or a wait set in
  progress and can end in an RCLError traceback. On leaving, the handlers found on entry are
  restored; once a stop was asked for, a repeat of it is ignored instead (Python's
  finalisation puts a Python handler back to the default action, so a second signal while
  the DDS threads wind down would end the process by the signal, exit 143, not 0).
- **Context**: :func:`parafoil_sim.ros_compat.ros_context`, with rclpy's signal handlers off.
- **Arguments**: ROS arguments rcl cannot parse, an argument that is not the program's, and
  the errors rclpy raises while the node is built from its parameters and names, as one line
  ``prog: why`` on stderr and exit 2.
- **Exit statuses** (:class:`parafoil_sim.cli.ExitStatus`, the one table): 0 after SIGINT or
  SIGTERM (also one that arrives while the node starts, :class:`StartInterrupted`); 2 for
  bad input at start (:class:`~parafoil_sim.cli.UsageError` and the program's ``refused``
  errors); any other status by :class:`NodeExit` (the recorder's full disk, 4; a failed
  write, 1).
- **The ready line** of an executable that subscribes (:class:`ReadyLine`: ``live_view``,
  ``recorder``): ``ready: ...`` on stdout once every topic has a matched publisher (the
  recorder also waits for its latched topics' messages), a warning when one is lost.
"""

import contextlib
from dataclasses import dataclass
import signal
import sys
import threading
from typing import Any, Callable, Iterator, Optional, Sequence

from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from parafoil_sim.cli import ExitStatus, UsageError
from parafoil_sim.ros_compat import (
    ensure_environment,
    fast_executor,
    own_arguments,
    ros_context,
    start_error,
    START_ERRORS,
)

#: The signals that stop every executable, the same way.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: Longest wait of the spin loop before it checks for SIGINT or SIGTERM, s.
SPIN_TIMEOUT_S = 0.1


class StartInterrupted(RuntimeError):
    """SIGINT or SIGTERM arrived while the node was starting: exit 0, nothing to end."""


class NodeExit(Exception):
    """End the executable with ``status`` and ``message`` as one line on stderr."""

    def __init__(self, message: str, status: ExitStatus) -> None:
        super().__init__(message)
        self.status = status


@contextlib.contextmanager
def stop_signals() -> Iterator[threading.Event]:
    """An event that SIGINT and SIGTERM set, for the time of the ``with`` block.

    On leaving, the handlers found on entry are put back, unless a stop was asked for: then
    the process is ending on that request, and a repeat of it is ignored (see the module's
    docstring).
    """
    stop = threading.Event()

    def on_signal(*_: Any) -> None:
        stop.set()

    previous = {signum: signal.signal(signum, on_signal) for signum in STOP_SIGNALS}
    try:
        yield stop
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_IGN if stop.is_set() else handler)


def _no_end(node: Node, failure: Optional[Exception]) -> None:
    """The default end of a node: nothing to finish."""


@dataclass(frozen=True)
class Program:
    """One ROS executable, as the runner needs it.

    ``build(stop)`` makes the node inside the context (``stop`` is set by a signal: a long
    start may watch it and raise :class:`StartInterrupted`); it may raise
    :class:`~parafoil_sim.cli.UsageError`, one of ``refused`` (both exit 2) or
    :class:`NodeExit`. ``help_text()`` is printed for ``-h``/``--help``; ``parse(own)``, if
    given, takes the arguments that are not ROS arguments instead (the recorder's
    ``--recover``) and returns an exit status to stop with, or None to run the node.
    ``prepare()`` runs before the context (numba's warm-up). ``spin_failures`` raised by a
    callback end the spin loop; ``end(node, failure)`` is then called once, after the loop
    however it ended (``failure`` None after a signal), and may raise :class:`NodeExit`.
    """

    name: str
    build: Callable[[threading.Event], Node]
    help_text: Callable[[], str]
    refused: tuple[type[Exception], ...] = ()
    parse: Optional[Callable[[list[str]], Optional[int]]] = None
    prepare: Callable[[], None] = lambda: None
    executor: Callable[[], Executor] = fast_executor
    spin_failures: tuple[type[Exception], ...] = ()
    end: Callable[[Node, Optional[Exception]], None] = _no_end


def start_message(error: Exception, prog: str) -> str:
    """One line for a node that rclpy cannot build from its arguments."""
    if isinstance(error, NameValidationException):
        return ' '.join(str(error).split()[:-1]).rstrip(':')  # the caret line says no more
    if isinstance(error, ParameterException):
        return f'{error} (see {prog} --help)'
    return start_error(error)


def _own_arguments(program: Program, own: list[str]) -> Optional[int]:
    """The exit status when the program's own arguments end it now (help, refusal), or None."""
    if program.parse is not None:
        return program.parse(own)
    if own in (['-h'], ['--help']):
        print(program.help_text())
        return ExitStatus.OK
    if own:
        print(
            f'{program.name}: unknown argument {own[0]!r}; see {program.name} --help',
            file=sys.stderr,
        )
        return ExitStatus.BAD_INPUT
    return None


def run(program: Program, args: Optional[Sequence[str]] = None) -> int:
    """Run ``program`` until SIGINT or SIGTERM; return its exit status (module docstring)."""
    argv = list(sys.argv if args is None else args)
    ensure_environment()
    try:
        own = own_arguments(argv)
    except UsageError as error:
        print(f'{program.name}: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    status = _own_arguments(program, own)
    if status is not None:
        return status
    with stop_signals() as stop:
        try:
            program.prepare()
            with ros_context(argv, signal_handler_options=SignalHandlerOptions.NO):
                return _spin(program, stop)
        except (UsageError, *program.refused) as error:
            print(f'{program.name}: {error}', file=sys.stderr)
            return ExitStatus.BAD_INPUT
        except NodeExit as error:
            print(f'{program.name}: {error}', file=sys.stderr)
            return error.status


def _spin(program: Program, stop: threading.Event) -> int:
    """Build the node, spin it until ``stop`` is set, end it; the exit status."""
    try:
        node = program.build(stop)
    except (ParameterException, NameValidationException, *START_ERRORS) as error:
        raise UsageError(start_message(error, program.name)) from None
    except StartInterrupted:
        return ExitStatus.OK  # stopped before it was ready: nothing to end
    executor = program.executor()
    executor.add_node(node)
    failure: Optional[Exception] = None
    try:
        try:
            while not stop.is_set() and node.context.ok():
                try:
                    executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
                except program.spin_failures as error:
                    failure = error
                    break
        except BaseException:
            program.end(node, None)  # still finish what runs (the recorder's file)
            raise
        program.end(node, failure)
    finally:
        executor.shutdown()
        node.destroy_node()
    return ExitStatus.OK


class ReadyLine:
    """Whether every topic of a subscribing node has a matched publisher, said when it changes.

    ``ready: every topic has a matched publisher (N topics); <where>`` on stdout (flushed: the
    tests and launch files wait for it) when the last topic gains one, and ``not ready: no
    publisher of <topics> (a ready line follows when one matches)`` as the node's warning when
    one loses it. ``where`` says what the node does with them (``serving <url>``). A node may
    also hold the line back for topics whose publishers matched but whose latched message has
    not arrived (the recorder: docs/recorder.md); that wait is logged once each time its topics
    change.
    """

    def __init__(self, node: Node) -> None:
        self.node = node
        self.ready = False
        self._awaiting: tuple[str, ...] = ()

    def update(
        self, missing: Sequence[str], topics: int, where: str, awaiting: Sequence[str] = ()
    ) -> None:
        """Take the topics without a matched publisher now, of ``topics`` in all.

        ``awaiting``: topics with a matched publisher whose latched message has not arrived.
        """
        if missing:
            if self.ready:
                self.node.get_logger().warning(
                    f'not ready: no publisher of {", ".join(missing)} (a ready line follows '
                    'when one matches)'
                )
            self.ready = False
            awaiting = ()
        elif awaiting:
            if tuple(awaiting) != self._awaiting:
                self.node.get_logger().info(
                    f'every topic has a matched publisher; waiting for the latched message of '
                    f'{", ".join(awaiting)} (it comes once the publisher has matched this '
                    "node's subscriptions too)"
                )
        elif not self.ready:
            self.ready = True
            print(f'ready: every topic has a matched publisher ({topics} topics); {where}',
                  flush=True)  # fmt: skip
        self._awaiting = tuple(awaiting)
