"""What an outside attack broke in opening_node and deploy (issue 22), against the installed
executables: bursts of deploy calls, concurrent deploy commands, bad names and timeouts,
signals while deploy waits, misspelled parameters, a signal during the node's start."""

import signal
import subprocess
import time
import warnings

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from node_helpers import (
    deploy_while_spinning,
    Graph,
    node_in,
    NodeProcess,
    run_deploy,
    start_deploy,
    watching,
)
import pytest
from rcl_interfaces.srv import SetParametersAtomically
import rclpy
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from suite_groups import ROS_GRAPH

from parafoil_sim.node.deploy_client import MAX_TIMEOUT_S
from parafoil_sim.node.parameters import NUMERIC_SPECS, TWIN_WATCH_SPEC
from parafoil_sim.node.services import ABORT, DEPLOY, DEPLOY_WITH_PARAMETERS, service_qos

pytestmark = ROS_GRAPH

NS = '/hardening'
NODE = f'{NS}/parafoil_opening'
#: A drop that stays active (230 s) while a burst or a race is answered, then is aborted; its
#: prediction is the validation case's (a few ms, well inside the budget on a loaded machine).
LONG_DROP = {'glide_duration_s': 10.0, 'real_time_factor': 0.05, 'update_rate_hz': 10.0}


@pytest.fixture(scope='module')
def node(venv_bin, tmp_path_factory):
    with node_in(venv_bin, tmp_path_factory.mktemp('hardening'), NS, signal.SIGINT) as process:
        process.wait_ready()
        yield process


@pytest.fixture(scope='module')
def graph(node):
    with watching(NS, 'hardening_test') as graph:
        yield graph


def abort(graph: Graph) -> None:
    """End the active drop, if any (a refusal means none was active)."""
    if graph.trigger(f'{NS}/{ABORT}').success:
        assert graph.spin_until(lambda: graph.recording.phases[-1:] == ['aborted'], 10.0)


def one_line(result: subprocess.CompletedProcess) -> bool:
    return len(result.stderr.splitlines()) == 1 and 'Traceback' not in result.stderr


# ------------------------------------------------------------------------- 1. bursts
@pytest.mark.parametrize('size', [32, 256])
@pytest.mark.parametrize(
    ('srv_type', 'name', 'accepted'),
    [
        (Trigger, DEPLOY, lambda reply: reply.success),
        (SetParametersAtomically, DEPLOY_WITH_PARAMETERS, lambda reply: reply.result.successful),
    ],
    ids=[DEPLOY, DEPLOY_WITH_PARAMETERS],
)
def test_a_burst_is_answered_in_full_with_exactly_one_accepted(
    graph, size, srv_type, name, accepted
):
    """One client sends ``size`` requests before it spins (22 of 32 were lost on main)."""
    graph.set_parameters(NODE, **LONG_DROP)
    client = graph.node.create_client(srv_type, f'{NS}/{name}', qos_profile=service_qos())
    try:
        assert client.wait_for_service(timeout_sec=10.0)
        futures = [client.call_async(srv_type.Request()) for _ in range(size)]
        answered = graph.spin_until(lambda: all(f.done() for f in futures), 60.0)
        done = [f for f in futures if f.done()]
        assert answered, f'{len(done)} of {size} answered'
        assert sum(accepted(f.result()) for f in done) == 1
    finally:
        graph.node.destroy_client(client)
        abort(graph)


# ------------------------------------------------------------------- 2. concurrency
#: Waves of 16 commands with at least :data:`REFUSED_AT_LEAST` refused (the race happened), of
#: at most :data:`WAVES_AT_MOST`: a wave in which the middleware kept commands from the node
#: (exit 3, or stuck in the middleware's start) is checked like the others and flown again.
WAVES_WANTED, WAVES_AT_MOST, REFUSED_AT_LEAST = 2, 4, 8
#: Each command's --timeout-s. A command finds the service within seconds or not at all: on
#: Kilted, quiet machine, one or two of 16 never matched it in 60 s (exit 3) while the rest were
#: answered within 0.2 s of the accepted one; 30 s is ample either way.
COMMAND_TIMEOUT_S = 30.0
#: A command still running three of its timeouts after the start is stuck (its stack is taken).
STUCK_AFTER_S = 3 * COMMAND_TIMEOUT_S


def stuck_before_any_request(stack: str) -> bool:
    """Whether a command's stack (the fault handler's: a block per thread, innermost frame
    first) shows the thread running ``run`` inside rclpy with ``DeployClient.__init__`` its
    innermost frame of ours: the client's node being made, before it sent anything (``run``
    calls the services after). Fast DDS 3.2 (Kilted) has deadlocked there with 16
    participants starting at once (docs/node.md)."""
    blocks, frames = [], []
    for line in stack.splitlines():
        if line.startswith(('Thread 0x', 'Current thread 0x')):
            frames = []
            blocks.append(frames)
        elif line.strip().startswith('File "') and blocks:
            frames.append(line.strip())
    for frames in blocks:
        ours = [f for f in frames if '/parafoil_sim/' in f]
        if any('/parafoil_sim/node/deploy_client.py' in f and f.endswith(' in run') for f in ours):
            return (
                '/rclpy/' in frames[0]
                and '/parafoil_sim/node/deploy_client.py' in ours[0]
                and ours[0].endswith(' in __init__')
            )
    return False


def test_a_stack_in_the_clients_start_is_told_from_one_in_a_call():
    start = (  # what a stuck command printed in a Kilted run of the suite (paths shortened)
        'Fatal Python error: Aborted\n\n'
        'Current thread 0x00007f899145a4c0 (most recent call first):\n'
        '  File "/v/site-packages/rclpy/node.py", line 1665 in create_publisher\n'
        '  File "/v/site-packages/rclpy/node.py", line 247 in __init__\n'
        '  File "/v/site-packages/parafoil_sim/node/deploy_client.py", line 234 in __init__\n'
        '  File "/v/site-packages/parafoil_sim/node/deploy_client.py", line 500 in run\n'
        '  File "/v/site-packages/parafoil_sim/node/deploy_client.py", line 545 in main\n'
    )
    other_thread = (
        'Thread 0x00007f8990000000 (most recent call first):\n'
        '  File "/v/site-packages/rclpy/executors.py", line 10 in spin_once\n\n'
    )
    in_a_call = start.replace('line 234 in __init__', 'line 300 in deploy')
    ours_innermost = start.replace('rclpy/node.py", line 1665', 'parafoil_sim/x.py", line 1')
    assert stuck_before_any_request(start)
    assert stuck_before_any_request(
        start.replace('Current thread', other_thread + 'Current thread')
    )
    assert not stuck_before_any_request(in_a_call)
    assert not stuck_before_any_request(ours_innermost)
    assert not stuck_before_any_request('pid 1: no stack within 10 s of SIGABRT')


def test_concurrent_deploy_commands_leave_exactly_the_accepted_values(graph, venv_bin):
    """16 deploy commands at once: one accepted, and the node holds its values (on main a
    refused command's value was left behind: 202, 216, 205 in three runs)."""
    graph.set_parameters(NODE, **LONG_DROP)
    raced, stuck_stacks = 0, []
    for _ in range(WAVES_AT_MOST):
        masses = [200.0 + i for i in range(1, 17)]
        commands = [
            start_deploy(
                venv_bin,
                '--node',
                NODE,
                '--load-mass-kg',
                f'{mass:g}',
                '--deploy-speed-mps',
                f'{30.0 + i:g}',
                '--timeout-s',
                f'{COMMAND_TIMEOUT_S:g}',
            )
            for i, mass in enumerate(masses)
        ]
        try:
            finished = graph.spin_until(
                lambda cs=commands: all(c.poll() is not None for c in cs), STUCK_AFTER_S
            )
            stuck = [] if finished else [c for c in commands if c.poll() is None]
            stacks = [c.stacks() for c in stuck]
            if not all(map(stuck_before_any_request, stacks)):
                pytest.fail(f'{len(stuck)} deploy commands did not return:\n' + '\n'.join(stacks))
            stuck_stacks += stacks  # they sent nothing: like exit 3, they changed nothing
            reached = [(i, c) for i, c in enumerate(commands) if c not in stuck]
            outputs = [c.communicate(timeout=5.0) for _, c in reached]
            statuses = [c.returncode for _, c in reached]
            # Exit 3: a command that found no service within its 30 s (above; and load
            # averages past 30 on two cores); it changed nothing either way (one atomic call
            # or none).
            assert statuses.count(0) == 1, [err for _, err in outputs]
            assert set(statuses) <= {0, 1, 3}, [err for _, err in outputs]
            winner = reached[statuses.index(0)][0]
            refused = [err for status, (_, err) in zip(statuses, outputs, strict=True) if status]
            assert all('a drop is active' in e for e in refused if 'refused' in e)
            values = graph.get_parameters(NODE, 'load_mass_kg', 'deploy_speed_mps')
            assert values == {'load_mass_kg': masses[winner], 'deploy_speed_mps': 30.0 + winner}
            raced += statuses.count(1) >= REFUSED_AT_LEAST
        finally:
            for command in commands:
                command.kill()
            abort(graph)
        if raced == WAVES_WANTED:
            break
    assert raced == WAVES_WANTED, (
        f'{raced} of {WAVES_AT_MOST} waves had {REFUSED_AT_LEAST} commands refused'
    )
    if stuck_stacks:
        warnings.warn(
            f'{len(stuck_stacks)} deploy command(s) stuck in the middleware while making their '
            'node, before any request (killed):\n' + '\n'.join(stuck_stacks),
            stacklevel=1,
        )


# ------------------------------------------------------------ 3. one line and exit 2
@pytest.mark.parametrize(
    'args',
    [
        ('--node', '/para-foil/parafoil_opening'),
        ('--node', '/a b/c'),
        ('--node', '/1abc/x'),
        ('--node', ''),
        ('--node', '/'),
        ('--timeout-s', 'inf'),
        ('--timeout-s', '1e300'),
        ('--timeout-s', '1e10'),
        ('--timeout-s', 'nan'),
        ('--timeout-s', ''),
        ('--load-mass-kg', ''),
    ],
)
def test_bad_names_and_timeouts_are_one_line_and_exit_2(venv_bin, args):
    result = run_deploy(venv_bin, *args)
    assert result.returncode == 2, result.stderr
    assert one_line(result), result.stderr
    assert result.stdout == ''


def test_a_timeout_over_the_limit_is_refused_naming_it(venv_bin):
    result = run_deploy(venv_bin, '--timeout-s', '1e10')
    assert f'{MAX_TIMEOUT_S:g}' in result.stderr


def test_a_node_that_is_not_an_opening_node_is_refused_with_exit_2(graph, venv_bin):
    """Another node of the namespace must not pass for the opening node (on main: a
    ValueError from zip(); a deploy of the namespace's opening node would be as wrong)."""
    other = rclpy.create_node('recorder', namespace=NS, context=graph.context)
    try:
        assert graph.spin_until(
            lambda: ('recorder', NS) in graph.node.get_node_names_and_namespaces(), 10.0
        )
        result = run_deploy(
            venv_bin, '--node', f'{NS}/recorder', '--load-mass-kg', '150', '--timeout-s', '20'
        )
    finally:
        other.destroy_node()
    assert result.returncode == 2, result.stderr
    assert one_line(result)
    assert 'is not an opening_node' in result.stderr
    assert graph.get_parameters(NODE, 'load_mass_kg')['load_mass_kg'] != 150.0


def test_a_node_that_serves_no_deploy_is_unreachable_not_refused(graph, venv_bin):
    """Alone in its namespace it may be an opening_node still in its start: exit 3."""
    lonely = rclpy.create_node('lonely', namespace='/lonely', context=graph.context)
    try:
        assert graph.spin_until(
            lambda: ('lonely', '/lonely') in graph.node.get_node_names_and_namespaces(), 10.0
        )
        result = run_deploy(venv_bin, '--node', '/lonely/lonely', '--timeout-s', '8')
    finally:
        lonely.destroy_node()
    assert result.returncode == 3, result.stderr
    assert one_line(result)
    assert 'not an opening_node, or one still starting' in result.stderr


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_while_deploy_waits_exits_130_in_one_line(graph, venv_bin, sig):
    """On main: an RCLError traceback and exit 1."""
    command = start_deploy(venv_bin, '--node', '/nobody/parafoil_opening', '--timeout-s', '60')
    try:
        name = f'deploy_client_{command.pid}'
        waiting = graph.spin_until(
            lambda: any(n == name for n, _ in graph.node.get_node_names_and_namespaces()), 30.0
        )
        assert waiting, 'the deploy client never joined the graph'
        command.send_signal(sig)
        out, err = command.communicate(timeout=10.0)
    finally:
        command.kill()
    assert command.returncode == 130, err
    assert err == 'deploy: interrupted\n'


# --------------------------------------------------------------- 5. misspelled names
def test_a_misspelled_parameter_is_refused_at_start_naming_the_nearest(venv_bin, tmp_path):
    """On main the typo was ignored and the drop flew 200 kg."""
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/typo', '-p', 'load_mas_kg:=250.0')
    assert node.process.wait(timeout=60) == 2
    err = node.stderr()
    assert len(err.splitlines()) == 1 and 'Traceback' not in err, err
    assert "'load_mas_kg'" in err and "'load_mass_kg'" in err


def test_a_misspelled_parameter_in_a_params_file_is_refused(venv_bin, tmp_path):
    params = tmp_path / 'typo.yaml'
    params.write_text('/**/parafoil_opening:\n  ros__parameters:\n    canopy_aera_m2: 40.0\n')
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/typo', '--params-file', str(params))
    assert node.process.wait(timeout=60) == 2
    assert "'canopy_aera_m2'" in node.stderr() and "'canopy_area_m2'" in node.stderr()


def test_a_known_rclpy_parameter_is_still_accepted(venv_bin, tmp_path):
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/simtime', '-p', 'use_sim_time:=false')
    try:
        node.wait_ready()
    finally:
        assert node.stop(signal.SIGINT) == 0


# ---------------------------------------------------------------- 6. smaller items
def test_sigterm_during_the_start_ends_it_at_once_without_ready(venv_bin, tmp_path):
    """On main SIGTERM during the twin watch took 4.2 to 5.8 s and logged ``ready:`` first."""
    graph = Graph('start_watch')
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/starting', twin_watch_s=None)
    try:
        # The node is on the graph from the start of its watch for a twin.
        on_graph = graph.spin_until(
            lambda: (
                ('parafoil_opening', '/starting') in graph.node.get_node_names_and_namespaces()
            ),
            60.0,
        )
        assert on_graph, node.output()
        sent = time.monotonic()
        node.process.send_signal(signal.SIGTERM)
        status = node.process.wait(timeout=30.0)
        elapsed_s = time.monotonic() - sent
    finally:
        node.stop(signal.SIGKILL)
        graph.close()
    assert status == 0
    assert 'ready:' not in node.output()
    # Before the fix the watch ran to its end and the node logged ready: first. The exit
    # itself (DDS teardown, the worker) takes 0.5 to 3.5 s on this machine, so the bound on
    # time is loose; bench/bench_attacks.py reports the time.
    assert elapsed_s < TWIN_WATCH_SPEC.default, elapsed_s


def test_deploy_wait_counts_every_message_at_1khz(graph, node, venv_bin):
    """On main ``deploy --wait`` counted 9 296 of 10 679 messages at 1 kHz; now it receives
    what a deep independent subscriber receives, and the node's own largest force."""
    abort(graph)  # no drop of an earlier test is active
    counter = Graph('force_counter')  # its own context: nothing else to take from the queue
    received = []
    sub = counter.node.create_subscription(
        Float64, f'{NS}/opening_force', lambda m: received.append(m.data), QoSProfile(depth=100000)
    )
    try:
        assert counter.spin_until(lambda: sub.get_publisher_count() > 0, 10.0)
        result = deploy_while_spinning(
            counter,
            venv_bin,
            '--node',
            NODE,
            '--wait',
            '--update-rate-hz',
            '1000',
            '--real-time-factor',
            '1',
            '--glide-duration-s',
            '2',
        )
        assert result.returncode == 0, result.stderr
        line = result.stdout.splitlines()[-1]
        seen = int(line.split(' in ')[-1].split()[0])
        counter.spin_until(lambda: len(received) >= seen, 10.0)  # the test's own backlog
    finally:
        counter.close()
    assert seen == len(received), line
    assert f'seen {max(received):.1f} N' in line
    node_line = [x for x in node.output().splitlines() if 'drop ended' in x][-1]
    assert node_line.endswith(f'largest opening force {max(received):.1f} N')


def test_abort_waits_for_discovery_before_saying_no_node(graph, venv_bin):
    """A running node is found within the timeout (the answer: no drop is active)."""
    abort(graph)  # no drop of an earlier test is active
    result = run_deploy(venv_bin, '--node', NODE, '--abort', '--timeout-s', '20', timeout_s=60)
    assert result.returncode == 1, result.stderr
    assert 'no drop is active' in result.stderr


# ------------------------------------------------------- hypothesis over the options
OPTIONS = [f'--{s.name.replace("_", "-")}' for s in NUMERIC_SPECS] + [
    '--node',
    '--timeout-s',
    '--defaults',
    '--abort',
    '--wait',
    '--bogus',
]
VALUES = st.one_of(
    st.sampled_from(['', ' ', 'inf', '-inf', 'nan', '1e300', '-1e300', '1e10', '0', '-0', '-1']),
    st.sampled_from(['/', '/a b/c', '/1abc/x', '/para-foil/x', 'x', '//', '~', '__ns:=/x']),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.text(max_size=8),
)
ARGS = st.lists(st.tuples(st.sampled_from(OPTIONS), st.none() | VALUES), max_size=4)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(pairs=ARGS)
def test_no_deploy_command_line_ends_in_a_traceback(venv_bin, pairs):
    """Names, numbers, infinities and empty strings: exit 0 to 3, never a traceback.

    No node runs in the namespace asked (``/fuzz``), and the timeout given last is short.
    """
    args = ['--node', '/fuzz/parafoil_opening']
    for option, value in pairs:
        args += [option] if value is None else [option, value.replace('\x00', '')]
    args += ['--timeout-s', '0.5']  # the last one given counts (a bad earlier one is refused)
    result = run_deploy(venv_bin, *args, timeout_s=60)
    assert 'Traceback' not in result.stderr, (args, result.stderr)
    assert result.returncode in (0, 1, 2, 3), (args, result.returncode, result.stderr)
    # rcl warns (twice) of a stray legacy remap rule (`__ns:=/x` outside --ros-args): its
    # lines, not ours.
    ours = [line for line in result.stderr.splitlines() if not line.startswith('[WARN]')]
    assert len(ours) <= 2, result.stderr
