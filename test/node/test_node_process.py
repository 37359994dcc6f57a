"""opening_node as a process: namespacing, the params file, clean shutdown on signals."""

import importlib.metadata
import os
from pathlib import Path
import signal
import subprocess
import sys

from node_helpers import Graph, NodeProcess, run_deploy, watching
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim import topics as contract
from parafoil_sim.model.parameters import InputError, SPECS_BY_NAME
from parafoil_sim.node.parameters import declarations

pytestmark = ROS_GRAPH

# Every relative topic of the contract (/diagnostics and /clock stay at the root).
TOPICS = tuple(t.name for t in contract.TOPICS if not t.name.startswith('/'))
# Every console script the package installs (setup.py entry points, as installed).
EXECUTABLES = tuple(
    sorted(
        ep.name
        for ep in importlib.metadata.distribution('parafoil_sim').entry_points
        if ep.group == 'console_scripts'
    )
)
INSTALLED_YAML = Path(sys.prefix) / 'share' / 'parafoil_sim' / 'config' / 'opening_node.yaml'


@pytest.fixture
def graph():
    graph = Graph('process_test')
    yield graph
    graph.close()


def names_in(graph, kind: str, timeout_s: float = 10.0):
    def current():
        if kind == 'topics':
            return {name for name, _ in graph.node.get_topic_names_and_types()}
        return {name for name, _ in graph.node.get_service_names_and_types()}

    if kind == 'services':
        wanted = {'/parafoil/deploy', '/parafoil/abort'}
    else:
        wanted = {f'/parafoil/{name}' for name in TOPICS}
    graph.spin_until(lambda: wanted <= current(), timeout_s)
    return current()


def test_namespace_moves_every_topic_and_service(venv_bin, tmp_path, graph):
    node = NodeProcess(
        venv_bin,
        tmp_path,
        '-r',
        '__ns:=/parafoil',
        '--params-file',
        str(INSTALLED_YAML),
        twin_watch_s=None,  # the shipped file's values, the twin watch's default among them
    )
    try:
        topics = names_in(graph, 'topics')
        services = names_in(graph, 'services')
        for name in TOPICS:
            assert f'/parafoil/{name}' in topics
            assert f'/{name}' not in topics
        for name in ('deploy', 'abort'):
            assert f'/parafoil/{name}' in services and f'/{name}' not in services
        assert '/parafoil/parafoil_opening/set_parameters_atomically' in services
        assert '/clock' not in topics  # only with publish_clock
        defaults = {d.name: d.default for d in declarations()}
        assert graph.get_parameters('/parafoil/parafoil_opening', *defaults) == defaults
        result = run_deploy(
            venv_bin,
            '--node',
            '/parafoil/parafoil_opening',
            '--real-time-factor',
            '20',
            '--glide-duration-s',
            '0.5',
            '--wait',
        )
        assert result.returncode == 0, result.stderr
        assert result.stdout.startswith('deployed: peak opening force 8655.0 N at 0.364 s')
        assert 'drop ended: idle' in result.stdout
        assert node.alive()
    finally:
        assert node.stop(signal.SIGINT) == 0, node.output()
    assert 'Traceback' not in node.stderr()


def test_params_file_wildcard_applies_in_any_namespace(venv_bin, tmp_path, graph):
    text = INSTALLED_YAML.read_text()
    text = text.replace('load_mass_kg: 200.0', 'load_mass_kg: 150.0')
    text = text.replace('frame_id: map', 'frame_id: odom')
    params = tmp_path / 'params.yaml'
    params.write_text(text)
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/deep/er', '--params-file', str(params))
    try:
        assert graph.spin_until(
            lambda: '/deep/er/deploy' in {n for n, _ in graph.node.get_service_names_and_types()},
            10.0,
        )
        values = graph.get_parameters('/deep/er/parafoil_opening', 'load_mass_kg', 'frame_id')
        assert values == {'load_mass_kg': 150.0, 'frame_id': 'odom'}
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.output()


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_drop_publishes_aborted_and_exits_cleanly(venv_bin, tmp_path, sig):
    ns = f'/signal_{sig.name.lower()}'
    node = NodeProcess(venv_bin, tmp_path, '-r', f'__ns:={ns}')
    try:
        with watching(ns, 'signal_test') as graph:
            rec = graph.recording
            reply = graph.trigger(f'{ns}/deploy')
            assert reply.success, reply.message
            assert graph.spin_until(lambda: 'initial_inflation' in rec.phases, 10.0)
            assert node.alive()
            node.process.send_signal(sig)
            # Followers of phase see the drop end: no hanging on a node that went away.
            assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 10.0), rec.phases
            status = node.process.wait(timeout=10.0)
    finally:
        node.stop(signal.SIGKILL)  # only if it is still running
    assert status == 0, node.output()
    assert 'Traceback' not in node.stderr(), node.stderr()


def test_signal_when_idle_exits_cleanly(venv_bin, tmp_path, graph):
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/signal_idle')
    try:
        assert graph.trigger('/signal_idle/abort').success is False
    finally:
        status = node.stop(signal.SIGINT)
    assert status == 0 and 'Traceback' not in node.stderr(), node.output()


def test_an_integer_for_a_double_is_accepted_at_start(venv_bin, tmp_path, graph):
    params = tmp_path / 'integers.yaml'
    params.write_text('/**:\n  ros__parameters:\n    canopy_area_m2: 50\n')
    node = NodeProcess(
        venv_bin,
        tmp_path,
        '-r',
        '__ns:=/ints',
        '-p',
        'load_mass_kg:=250',
        '--params-file',
        str(params),
    )
    try:
        assert graph.spin_until(
            lambda: '/ints/deploy' in {n for n, _ in graph.node.get_service_names_and_types()},
            10.0,
        )
        values = graph.get_parameters('/ints/parafoil_opening', 'load_mass_kg', 'canopy_area_m2')
        assert values == {'load_mass_kg': 250.0, 'canopy_area_m2': 50.0}
        assert all(isinstance(v, float) for v in values.values())
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.output()


def bare_environment() -> dict[str, str]:
    """What a user may have: PATH (without the venv) and this session's domain settings."""
    env = {'PATH': '/usr/local/bin:/usr/bin:/bin'}
    for name in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
        env[name] = os.environ[name]
    return env


def start(venv_bin: str, exe: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [os.path.join(venv_bin, exe), *args],
        env=bare_environment(),
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def console_scripts() -> list[str]:
    scripts = importlib.metadata.distribution('parafoil_sim').entry_points
    return sorted(e.name for e in scripts if e.group == 'console_scripts')


def test_every_console_script_is_checked_here():
    assert console_scripts() == sorted(EXECUTABLES)


@pytest.mark.parametrize('exe', EXECUTABLES)
def test_every_executable_runs_by_full_path_with_nothing_set(venv_bin, tmp_path, exe):
    done = start(venv_bin, exe, '--help', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert 'Traceback' not in done.stderr and done.stdout.startswith('usage:')


def test_simulate_opening_runs_with_nothing_set(venv_bin, tmp_path):
    done = start(venv_bin, 'simulate_opening', '--json', cwd=tmp_path)
    assert done.returncode == 0 and 'Traceback' not in done.stderr, done.stderr


def test_opening_node_help_lists_parameters_services_and_topics(venv_bin, tmp_path):
    done = start(venv_bin, 'opening_node', '--help', cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for declaration in declarations():
        assert f'  {declaration.name}, ' in done.stdout
    for name in ('deploy', 'abort', *TOPICS):
        assert f'  {name}: ' in done.stdout
    assert ' 1;' not in done.stdout and 'dimensionless' in done.stdout


def test_the_node_and_deploy_work_with_nothing_set(venv_bin, tmp_path):
    env = bare_environment()
    command = [os.path.join(venv_bin, 'opening_node'), '--ros-args', '-r', '__ns:=/bare']
    node = subprocess.Popen(command, env=env, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        done = start(
            venv_bin,
            'deploy',
            '--node',
            '/bare/parafoil_opening',
            '--real-time-factor',
            '20',
            '--glide-duration-s',
            '0.1',
            '--wait',
            cwd=tmp_path,
        )
        assert done.returncode == 0, done.stderr
        assert 'drop ended: idle' in done.stdout
    finally:
        node.send_signal(signal.SIGINT)
        assert node.wait(timeout=10.0) == 0
    assert 'Traceback' not in node.stderr.read()


BAD_STARTS = {
    'yaml_syntax': ('--params-file', '{yaml_syntax}'),
    'binary': ('--params-file', '{binary}'),
    'missing_file': ('--params-file', '{missing}'),
    'no_value': ('-p', 'load_mass_kg'),
    'negative': ('-p', 'load_mass_kg:=-250.0'),
    'nan': ('-p', 'load_mass_kg:=nan'),
    'open_end': ('-p', 'load_mass_kg:=0'),
    'negative_watch': ('-p', 'twin_watch_s:=-1.0'),
    'a_word': ('-p', 'load_mass_kg:=heavy'),
    'dash_namespace': ('-r', '__ns:=/para-foil'),
    'space_namespace': ('-r', '__ns:=/a b'),
    'digit_namespace': ('-r', '__ns:=/1a'),
    'dash_node_name': ('-r', '__node:=para-foil'),
}


@pytest.mark.parametrize('case', sorted(BAD_STARTS))
def test_bad_start_input_is_one_line_and_exit_2(venv_bin, tmp_path, case):
    (tmp_path / 'syntax.yaml').write_text('/**:\n  ros__parameters: [\n')
    (tmp_path / 'binary.yaml').write_bytes(bytes(range(256)) * 4)
    files = {
        'yaml_syntax': tmp_path / 'syntax.yaml',
        'binary': tmp_path / 'binary.yaml',
        'missing': tmp_path / 'missing.yaml',
    }
    args = [arg.format(**files) for arg in BAD_STARTS[case]]
    done = start(venv_bin, 'opening_node', '--ros-args', *args, cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith('opening_node: '), done.stderr
    assert 'Traceback' not in done.stderr
    named = {'load_mass_kg', 'twin_watch_s', 'params file', 'namespace', 'node name'}
    named.add('unknown ROS arguments')
    assert any(word in lines[0] for word in named), lines[0]
    if case in ('negative', 'nan', 'open_end'):
        value = float(args[1].split(':=')[1])
        with pytest.raises(InputError) as refused:
            SPECS_BY_NAME['load_mass_kg'].check(value)
        assert lines[0] == f'opening_node: {refused.value}'


@pytest.mark.parametrize('exe', ['recorder', 'deploy'])
def test_the_other_ros_executables_refuse_a_bad_params_file_in_one_line(venv_bin, tmp_path, exe):
    (tmp_path / 'syntax.yaml').write_text('/**:\n  ros__parameters: [\n')
    done = start(venv_bin, exe, '--ros-args', '--params-file', 'syntax.yaml', cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'{exe}: ') and 'params file' in lines[0]
