"""The one runner of the ROS executables (parafoil_sim.ros_runner), in process.

The executables themselves are run as installed processes in test_node_process.py,
test_recorder_node.py, test_live_view.py, test_homing_guidance_node.py and
test_deploy_hardening.py; here the runner's own rules are checked against a stand-in node.
"""

import os
import signal

import pytest
from rclpy.node import Node

from parafoil_sim.cli import ExitStatus, UsageError
from parafoil_sim.ros_runner import NodeExit, Program, run, STOP_SIGNALS, stop_signals


@pytest.fixture
def handlers():
    """The handlers before the test, put back after it whatever it did."""
    before = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}
    yield before
    for signum, handler in before.items():
        signal.signal(signum, handler)


def test_the_old_handlers_are_restored_when_no_stop_came(handlers):
    with stop_signals() as stop:
        assert all(signal.getsignal(s) != handlers[s] for s in STOP_SIGNALS)
        assert not stop.is_set()
    assert {s: signal.getsignal(s) for s in STOP_SIGNALS} == handlers


@pytest.mark.parametrize('signum', STOP_SIGNALS, ids=['SIGINT', 'SIGTERM'])
def test_a_signal_sets_the_stop_and_a_repeat_is_then_ignored(handlers, signum):
    with stop_signals() as stop:
        os.kill(os.getpid(), signum)
        assert stop.wait(5.0)  # the handler runs in this (the main) thread
    assert all(signal.getsignal(s) == signal.SIG_IGN for s in STOP_SIGNALS)
    os.kill(os.getpid(), signum)  # ignored: the test goes on


class _Stand(Node):
    def __init__(self, ended: list) -> None:
        super().__init__('runner_test_stand')
        self.ended = ended


def _program(build, end=None, **kwargs) -> Program:
    def record_end(node, failure):
        node.ended.append(failure)
        if end is not None:
            end(node, failure)

    return Program('stand', build=build, help_text=lambda: 'stand help', end=record_end, **kwargs)


def test_a_stop_ends_the_loop_and_the_node_is_ended_once(handlers):
    ended: list = []

    def build(stop):
        stop.set()  # as a signal during the start would
        return _Stand(ended)

    assert run(_program(build), ['stand']) == ExitStatus.OK
    assert ended == [None]


def test_bad_input_at_build_is_one_line_and_exit_2(handlers, capfd):
    def build(stop):
        raise UsageError('parameter x is bad')

    assert run(_program(build), ['stand']) == ExitStatus.BAD_INPUT
    assert capfd.readouterr().err == 'stand: parameter x is bad\n'


def test_an_end_that_fails_gives_its_status_in_one_line(handlers, capfd):
    def build(stop):
        stop.set()
        return _Stand([])

    def end(node, failure):
        raise NodeExit('disk full writing f', ExitStatus.DISK_FULL)

    assert run(_program(build, end), ['stand']) == ExitStatus.DISK_FULL
    assert capfd.readouterr().err == 'stand: disk full writing f\n'


def test_help_and_an_unknown_argument(handlers, capfd):
    program = _program(lambda stop: pytest.fail('no node for --help'))
    assert run(program, ['stand', '--help']) == ExitStatus.OK
    assert capfd.readouterr().out == 'stand help\n'
    assert run(program, ['stand', '--frobnicate']) == ExitStatus.BAD_INPUT
    assert "unknown argument '--frobnicate'" in capfd.readouterr().err
