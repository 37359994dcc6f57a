"""opening_node as a process: namespacing, the params file, clean shutdown on signals."""

from pathlib import Path
import signal
import sys

import pytest
from test_node_support import Graph, NodeProcess, run_deploy

from parafoil_sim import topics as contract
from parafoil_sim.node.parameters import declarations

# Every relative topic of the contract (/diagnostics and /clock stay at the root).
TOPICS = tuple(t.name for t in contract.TOPICS if not t.name.startswith('/'))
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
def test_signal_during_a_drop_exits_cleanly(venv_bin, tmp_path, graph, sig):
    ns = f'/signal_{sig.name.lower()}'
    node = NodeProcess(venv_bin, tmp_path, '-r', f'__ns:={ns}')
    try:
        reply = graph.trigger(f'{ns}/deploy')
        assert reply.success, reply.message
        graph.spin_for(0.3)
        assert node.alive()
    finally:
        status = node.stop(sig)
    assert status == 0, node.output()
    assert 'Traceback' not in node.stderr(), node.stderr()


def test_signal_when_idle_exits_cleanly(venv_bin, tmp_path, graph):
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/signal_idle')
    try:
        assert graph.trigger('/signal_idle/abort').success is False
    finally:
        status = node.stop(signal.SIGINT)
    assert status == 0 and 'Traceback' not in node.stderr(), node.output()


@pytest.mark.parametrize('value', ['250', '-250.0', 'nan'])
def test_a_bad_start_parameter_exits_2_naming_it(venv_bin, tmp_path, value):
    node = NodeProcess(venv_bin, tmp_path, '-p', f'load_mass_kg:={value}')
    try:
        status = node.process.wait(timeout=20.0)
    finally:
        node.stop(signal.SIGKILL)
    assert status == 2, node.output()
    assert 'load_mass_kg' in node.stderr() and 'Traceback' not in node.stderr()
