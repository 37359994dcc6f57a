"""homing_guidance's parameters, as a user sets them (issues 25 and 28).

A misspelled name is refused at start (as opening_node refuses one), not silently ignored;
``control_rate_hz`` is read at start, and a run-time change is refused with a reason instead
of answering success and changing nothing; its bound is the offline tools' one spec.
"""

import os
import subprocess

from node_helpers import Graph
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim.dispersion.config import CONTROL_RATE_SPEC as DISPERSION_RATE_SPEC
from parafoil_sim.node.homing_guidance import PARAMETERS_BY_NAME
from parafoil_sim.sensors.settings import (
    DEPLOY_LATITUDE_DEFAULT_DEG,
    DEPLOY_LONGITUDE_DEFAULT_DEG,
)

pytestmark = ROS_GRAPH

NS = '/homing_parameters'
NODE = f'{NS}/homing_guidance'


def _run(venv_bin: str, *params: str) -> subprocess.CompletedProcess:
    args = [a for p in params for a in ('-p', p)]
    return subprocess.run(
        [os.path.join(venv_bin, 'homing_guidance'), '--ros-args', '-r', f'__ns:={NS}', *args],
        capture_output=True, text=True, timeout=30,
    )  # fmt: skip


@pytest.mark.parametrize(
    ('param', 'nearest'),
    [('target_lattitude_deg:=47.4', 'target_latitude_deg'), ('contrl_rate_hz:=5.0', None)],
)
def test_a_misspelled_parameter_is_refused_naming_the_nearest(venv_bin, param, nearest):
    done = _run(venv_bin, param)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
    name = param.split(':=')[0]
    assert lines[0].startswith(f"homing_guidance: unknown parameter '{name}'"), lines
    if nearest is not None:
        assert f"did you mean '{nearest}'?" in lines[0], lines


def test_control_rate_is_read_at_start_and_a_change_refused_with_a_reason(venv_bin, tmp_path):
    log = open(tmp_path / 'homing_guidance.err', 'wb')
    process = subprocess.Popen(
        [os.path.join(venv_bin, 'homing_guidance'), '--ros-args', '-r', f'__ns:={NS}',
         '-p', 'control_rate_hz:=20.0'],
        stdout=subprocess.DEVNULL, stderr=log,
    )  # fmt: skip
    graph = Graph('homing_parameters_test')
    try:
        assert graph.get_parameters(NODE, 'control_rate_hz') == {'control_rate_hz': 20.0}
        result = graph.set_parameters(NODE, control_rate_hz=50.0)
        assert not result.result.successful
        assert 'control_rate_hz' in result.result.reason and 'read' in result.result.reason
        assert graph.get_parameters(NODE, 'control_rate_hz') == {'control_rate_hz': 20.0}
        # A gain is still set at run time (the next drop's controller takes it).
        assert graph.set_parameters(NODE, loiter_brake=0.3).result.successful
        assert graph.get_parameters(NODE, 'loiter_brake') == {'loiter_brake': 0.3}
    finally:
        graph.close()
        process.terminate()
        status = process.wait(timeout=20)
        log.close()
    assert status == 0
    assert 'Traceback' not in (tmp_path / 'homing_guidance.err').read_text()


def test_the_rate_bound_and_the_default_target_are_stated_once():
    """Issue 25: 1-100 Hz in the node against (0, 1000] Hz offline; the deploy point's digits."""
    assert PARAMETERS_BY_NAME['control_rate_hz'] is DISPERSION_RATE_SPEC
    assert PARAMETERS_BY_NAME['target_latitude_deg'].default == DEPLOY_LATITUDE_DEFAULT_DEG
    assert PARAMETERS_BY_NAME['target_longitude_deg'].default == DEPLOY_LONGITUDE_DEFAULT_DEG


def test_the_canopys_trim_is_a_parameter_refused_out_of_its_bound(venv_bin):
    """Issue 26: the rigid body's stack is told its trim angle of attack; 60 deg is refused."""
    spec = PARAMETERS_BY_NAME['trim_angle_of_attack_deg']
    assert (spec.default, spec.lower, spec.upper) == (0.0, -45.0, 45.0)
    done = _run(venv_bin, 'trim_angle_of_attack_deg:=60.0')
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'trim_angle_of_attack_deg' in lines[0], done.stderr
