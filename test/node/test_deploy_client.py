"""The installed `deploy` executable against the installed opening_node."""

from node_helpers import (
    deploy_while_spinning,
    node_and_graph,
    run_deploy,
    stamp_ns,
    start_deploy,
)
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim.model.parameters import INPUT_SPECS, InputError
from parafoil_sim.node.parameters import declarations, NUMERIC_SPECS
from parafoil_sim.node.parameters import NUMERIC_BY_NAME as SPECS

pytestmark = ROS_GRAPH

NS = '/client'
NODE = f'{NS}/parafoil_opening'


node, graph = node_and_graph(NS, 'client')


ALL_NAMES = [d.name for d in declarations()]


def complete(rec) -> bool:
    """Every topic holds one message per tick received on odometry."""
    return {len(v) for v in rec.floats.values()} == {len(rec.odometry)}


@pytest.mark.parametrize('extra', [(), ('--wait',), ('--load-mass-kg', '100'), ('--abort',)])
def test_no_node_exits_3_saying_there_is_no_node(venv_bin, extra):
    result = run_deploy(venv_bin, '--node', '/nobody/parafoil_opening', '--timeout-s', '1', *extra)
    assert result.returncode == 3
    assert result.stderr.startswith('deploy: unreachable: no node /nobody/parafoil_opening')
    assert result.stdout == ''


@pytest.mark.parametrize(
    'args',
    [('--timeout-s', '0'), ('--load-mass-kg', 'heavy'), ('--abort', '--load-mass-kg', '100')],
)
def test_bad_command_line_exits_2_in_one_line(venv_bin, args):
    result = run_deploy(venv_bin, *args)
    assert result.returncode == 2
    assert len(result.stderr.splitlines()) == 1 and 'Traceback' not in result.stderr


def test_help_says_what_options_left_out_do(venv_bin):
    result = run_deploy(venv_bin, '--help')
    assert result.returncode == 0
    text = ' '.join(result.stdout.split())
    assert "Options left out keep the node's current values" in text
    assert '--defaults' in text and '--abort' in text


@pytest.mark.parametrize(
    ('option', 'value'),
    [
        ('--load-mass-kg', '-1'),
        ('--load-mass-kg', 'nan'),
        ('--load-mass-kg', '0'),
        ('--deploy-speed-mps', '301'),
        ('--deploy-angle-deg', '-91'),
        ('--canopy-area-m2', 'inf'),
        ('--real-time-factor', '1000'),
    ],
)
def test_a_bad_value_exits_2_with_the_model_message_and_changes_nothing(
    venv_bin, graph, option, value
):
    before = graph.get_parameters(NODE, *ALL_NAMES)
    # A valid option beside the bad one is not applied either.
    result = run_deploy(venv_bin, '--node', NODE, '--parafoil-mass-kg', '5', option, value)
    spec = SPECS[option[2:].replace('-', '_')]
    with pytest.raises(InputError) as refused:
        spec.check(float(value))
    assert result.returncode == 2, result.stdout
    assert str(refused.value) in result.stderr and len(result.stderr.splitlines()) == 1
    assert ' 1 ' not in result.stderr
    assert result.stdout == ''
    assert graph.get_parameters(NODE, *ALL_NAMES) == before


def test_a_deploy_refused_during_a_drop_leaves_every_parameter(venv_bin, graph):
    rec = graph.recording
    rec.clear()
    before = graph.get_parameters(NODE, *ALL_NAMES)
    assert graph.trigger(f'{NS}/deploy').success
    try:
        assert graph.spin_until(lambda: 'initial_inflation' in rec.phases, 10.0), rec.phases
        for args in (('--load-mass-kg', '300'), ('--defaults', '--deploy-speed-mps', '50')):
            result = run_deploy(venv_bin, '--node', NODE, *args)
            assert result.returncode == 1
            assert 'a drop is active' in result.stderr
            assert graph.get_parameters(NODE, *ALL_NAMES) == before, args
    finally:
        aborted = run_deploy(venv_bin, '--node', NODE, '--abort')
    assert aborted.returncode == 0 and aborted.stdout.startswith('aborted at t = ')
    assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 10.0), rec.phases
    again = run_deploy(venv_bin, '--node', NODE, '--abort')
    assert again.returncode == 1 and 'no drop is active' in again.stderr


def test_options_left_out_keep_the_node_values_and_defaults_resets_the_inputs(venv_bin, graph):
    rec = graph.recording
    fast = ('--real-time-factor', '20', '--glide-duration-s', '0.1')
    try:
        assert graph.set_parameters(
            NODE, load_mass_kg=250.0, canopy_area_m2=50.0
        ).result.successful
        rec.clear()
        result = deploy_while_spinning(
            graph, venv_bin, '--node', NODE, '--deploy-speed-mps', '45', *fast, '--wait'
        )
        assert result.returncode == 0, result.stderr
        values = graph.get_parameters(NODE, 'load_mass_kg', 'canopy_area_m2', 'deploy_speed_mps')
        assert values == {'load_mass_kg': 250.0, 'canopy_area_m2': 50.0, 'deploy_speed_mps': 45.0}
        result = deploy_while_spinning(
            graph, venv_bin, '--node', NODE, '--defaults', *fast, '--wait'
        )
        assert result.returncode == 0, result.stderr
        defaults = {s.name: s.default for s in INPUT_SPECS}
        assert graph.get_parameters(NODE, *defaults) == defaults
        assert graph.get_parameters(NODE, 'real_time_factor') == {'real_time_factor': 20.0}
        assert result.stdout.startswith('deployed: peak opening force 8655.0 N at 0.364 s')
        # Leave no message of these drops in flight for the next test.
        assert graph.spin_until(lambda: rec.phases.count('idle') == 2 and complete(rec), 10.0)
    finally:
        restored = graph.set_parameters(NODE, **{s.name: s.default for s in NUMERIC_SPECS})
        assert restored.result.successful


def test_parameters_are_set_and_a_relative_node_name_resolves_in_the_namespace(venv_bin, graph):
    rec = graph.recording
    rec.clear()
    result = deploy_while_spinning(
        graph,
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
        assert rec.odometry[0].twist.twist.linear.x == 50.0  # the state at t = 0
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
