"""calibrate_descent's params file as the installed opening_node reads it (a ROS process).

A short straight drop (wind 2.5 m/s east, -1 m/s north, noise on) recorded offline
(:mod:`descent_recording`) and fitted: the node started with ``--params-file`` on the
written file holds every value of it.
"""

import signal

from descent_recording import record_drop
from node_helpers import Graph, NodeProcess
import pytest
from suite_groups import ROS_GRAPH
import yaml

from parafoil_sim.calibration.calibrate_descent import main
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.sensors.settings import TelemetrySettings

pytestmark = ROS_GRAPH


@pytest.fixture
def graph():
    graph = Graph('calibrate_descent_test')
    yield graph
    graph.close()


def test_the_node_takes_the_written_params_file(venv_bin, tmp_path, graph, capsys):
    telemetry = TelemetrySettings(
        wind_east_mps=2.5, wind_north_mps=-1.0, sensor_noise=True, noise_seed=5
    )
    settings = DropSettings(inputs=OpeningInputs(deploy_altitude_m=900.0), telemetry=telemetry)
    recording, params = tmp_path / 'drop.mcap', tmp_path / 'fitted.yaml'
    record_drop(recording, settings, [(0.0, 0.0, 0.0)], 25.0, 5.0)
    status = main(
        ['--recording', str(recording), '--params-out', str(params), '--deploy-altitude-m', '900']
    )
    assert status == 0, capsys.readouterr().err
    written = yaml.safe_load(params.read_text())['/**/parafoil_opening']['ros__parameters']
    assert {'lift_area_full_ratio', 'drag_area_full_ratio', 'wind_east_mps'} <= set(written)
    node = NodeProcess(venv_bin, tmp_path, '-r', '__ns:=/fitted', '--params-file', str(params))
    try:
        assert graph.spin_until(
            lambda: '/fitted/deploy' in {n for n, _ in graph.node.get_service_names_and_types()},
            30.0,
        ), node.output()
        values = graph.get_parameters('/fitted/parafoil_opening', *written)
        assert values == written
    finally:
        assert node.stop(signal.SIGTERM) == 0, node.output()
