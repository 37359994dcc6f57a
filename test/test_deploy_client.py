"""The installed `deploy` executable against the installed opening_node."""

import signal
import time

import pytest
from test_node_support import node_in, run_deploy, stamp_ns, start_deploy, watching

NS = '/client'
NODE = f'{NS}/parafoil_opening'


@pytest.fixture(scope='module')
def node(venv_bin, tmp_path_factory):
    with node_in(venv_bin, tmp_path_factory.mktemp('client'), NS, signal.SIGINT) as process:
        yield process


@pytest.fixture(scope='module')
def graph(node):
    with watching(NS, 'client_test') as graph:
        yield graph


def test_unreachable_node_exits_3_within_the_timeout(venv_bin):
    start = time.monotonic()
    result = run_deploy(venv_bin, '--node', '/nobody/parafoil_opening', '--timeout-s', '1')
    assert result.returncode == 3
    assert 'unreachable' in result.stderr and '/nobody/deploy' in result.stderr
    assert result.stdout == ''
    assert time.monotonic() - start < 8.0


def test_unreachable_with_parameters_names_the_parameter_service(venv_bin):
    result = run_deploy(
        venv_bin, '--node', '/nobody/parafoil_opening', '--load-mass-kg', '100', '--timeout-s', '1'
    )
    assert result.returncode == 3
    assert '/nobody/parafoil_opening/set_parameters_atomically' in result.stderr


def test_bad_command_line_exits_2(venv_bin):
    assert run_deploy(venv_bin, '--timeout-s', '0').returncode == 2
    assert run_deploy(venv_bin, '--load-mass-kg', 'heavy').returncode == 2


@pytest.mark.parametrize(
    ('option', 'value'),
    [
        ('--load-mass-kg', '-1'),
        ('--load-mass-kg', 'nan'),
        ('--deploy-speed-mps', '301'),
        ('--deploy-angle-deg', '-91'),
        ('--canopy-area-m2', 'inf'),
        ('--real-time-factor', '1000'),
    ],
)
def test_out_of_range_is_refused_with_the_node_reason(venv_bin, node, option, value):
    result = run_deploy(venv_bin, '--node', NODE, option, value)
    assert result.returncode == 1, result.stdout
    parameter = option[2:].replace('-', '_')
    assert result.stderr.startswith('deploy: refused:') and parameter in result.stderr
    assert 'deployed' not in result.stdout


def test_the_parameter_set_is_atomic(venv_bin, graph):
    result = run_deploy(
        venv_bin, '--node', NODE, '--load-mass-kg', '150', '--canopy-area-m2', '5e3'
    )
    assert result.returncode == 1 and 'canopy_area_m2' in result.stderr
    values = graph.get_parameters(NODE, 'load_mass_kg', 'canopy_area_m2')
    assert values == {'load_mass_kg': 200.0, 'canopy_area_m2': 60.0}


def test_an_open_endpoint_is_refused_by_the_deploy_with_its_reason(venv_bin, graph):
    try:
        result = run_deploy(venv_bin, '--node', NODE, '--drag-area-spread-ratio', '0')
        assert result.returncode == 1
        assert 'drag_area_spread_ratio = 0 1 is outside (0, 2] 1' in result.stderr
    finally:
        assert graph.set_parameters(NODE, drag_area_spread_ratio=0.8).result.successful


def test_parameters_are_set_and_a_relative_node_name_resolves_in_the_namespace(venv_bin, graph):
    rec = graph.recording
    rec.clear()
    result = run_deploy(
        venv_bin,
        '--deploy-speed-mps',
        '50',
        '--glide-duration-s',
        '0.2',
        '--real-time-factor',
        '10',
        '--ros-args',
        '-r',
        f'__ns:={NS}',
    )
    try:
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith('deployed: peak opening force')
        assert graph.get_parameters(NODE, 'deploy_speed_mps')['deploy_speed_mps'] == 50.0
        assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 10.0), rec.phases
        assert rec.odometry[0].twist.twist.linear.x == 50.0
    finally:
        restored = graph.set_parameters(
            NODE, deploy_speed_mps=40.0, glide_duration_s=10.0, real_time_factor=1.0
        )
        assert restored.result.successful


def test_wait_ends_non_zero_when_the_drop_is_aborted_and_deploy_refused_meanwhile(venv_bin, graph):
    rec = graph.recording
    rec.clear()
    client = start_deploy(venv_bin, '--node', NODE, '--wait', '--timeout-s', '5')
    try:
        assert graph.spin_until(lambda: 'initial_inflation' in rec.phases, 10.0), rec.phases
        second = run_deploy(venv_bin, '--node', NODE)
        assert second.returncode == 1 and 'a drop is active' in second.stderr
        assert graph.trigger(f'{NS}/abort').success
        out, err = client.communicate(timeout=10.0)
    finally:
        client.kill()
    assert client.returncode == 1, err
    assert out.startswith('deployed: ') and 'drop ended: aborted' in out


@pytest.mark.parametrize('altitude', ['20', '0'])
def test_wait_reports_a_touchdown(venv_bin, graph, altitude):
    rec = graph.recording
    rec.clear()
    result = run_deploy(
        venv_bin,
        '--node',
        NODE,
        '--deploy-altitude-m',
        altitude,
        '--deploy-angle-deg',
        '80',
        '--real-time-factor',
        '5',
        '--wait',
    )
    try:
        assert result.returncode == 0, result.stderr
        assert 'drop ended: landed' in result.stdout
        assert graph.spin_until(lambda: rec.phases[-1:] == ['landed'], 5.0), rec.phases

        # The last state published is the touchdown. Reliable delivery may repair a lost
        # sample late (after a heartbeat), so wait for it rather than for a fixed time, and
        # take the newest stamp, not the last arrival (stamps never go back between drops).
        def newest():
            return max(rec.odometry, key=lambda m: stamp_ns(m.header.stamp))

        graph.spin_until(lambda: rec.odometry and newest().pose.pose.position.z == 0.0, 5.0)
        assert newest().pose.pose.position.z == 0.0
    finally:
        restored = graph.set_parameters(
            NODE, deploy_altitude_m=530.0, deploy_angle_deg=3.0, real_time_factor=1.0
        )
        assert restored.result.successful
