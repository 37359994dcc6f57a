"""The node's rigid-body mode without a ROS graph: the setting, its refusals, the diagnostics."""

import math

import pytest
from rclpy.parameter import Parameter

from parafoil_sim.model.parameters import InputError
from parafoil_sim.model.rigid_stepper import RigidBodySample
from parafoil_sim.node import deploy_client
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.health import drop_status
from parafoil_sim.node.parameters import declarations, refusal

RIGID = {'descent_model': 'rigid_body', 'deploy_altitude_m': 300.0, 'glide_duration_s': 5.0}


def test_the_setting_defaults_to_the_point_mass_and_refuses_other_names():
    assert DropSettings().descent_model == 'point_mass'
    assert DropSettings.from_values(RIGID).descent_model == 'rigid_body'
    with pytest.raises(InputError, match="descent_model = 'rigid' is not one of point_mass"):
        DropSettings.from_values({'descent_model': 'rigid'})
    default = {d.name: d.default for d in declarations()}['descent_model']
    assert default == 'point_mass'
    reason = refusal([Parameter('descent_model', value='six_dof')])
    assert reason == "descent_model = 'six_dof' is not one of point_mass, rigid_body"
    assert refusal([Parameter('descent_model', value='rigid_body')]) is None


def test_a_reefed_rigid_body_flies_in_the_node():
    reefed = {**RIGID, 'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}
    session, ticks = session_ticks(reefed)
    assert session.phase == 'idle' and isinstance(ticks[-1].sample, RigidBodySample)
    assert ticks[-1].time_s == pytest.approx(session.end_time_s)  # flown t_f2 + the glide
    assert dict(drop_status(session, 100.0, 1).values)['angle_of_attack_deg']


def test_deploy_sends_the_descent_model_as_a_string_parameter():
    parser = deploy_client.build_parser()
    options = parser.parse_args(['--descent-model', 'rigid_body', '--load-mass-kg', '150'])
    values = deploy_client.requested_values(options)
    assert values == {'load_mass_kg': 150.0, 'descent_model': 'rigid_body'}
    message = deploy_client.parameter_value(values['descent_model'])
    assert (message.type, message.string_value) == (4, 'rigid_body')  # PARAMETER_STRING
    assert deploy_client.parameter_value(150.0).double_value == 150.0
    defaults = deploy_client.requested_values(parser.parse_args(['--defaults']))
    assert 'descent_model' not in defaults  # a node setting: --defaults keeps it
    with pytest.raises(SystemExit) as refused:
        parser.parse_args(['--descent-model', 'rigid'])
    assert refused.value.code == 2


def session_ticks(values, period_s=0.1):
    session = DropSession(DropSettings.from_values(values), 0.0, 0)
    wall, ticks = 0.0, []
    while not session.finished:
        ticks.append(session.tick(wall))
        wall += period_s
    return session, ticks


def test_the_diagnostics_carry_alpha_and_beta_of_the_rigid_body_only():
    session, ticks = session_ticks(RIGID)
    assert isinstance(ticks[-1].sample, RigidBodySample)
    assert session.telemetry is ticks[-1].telemetry
    values = dict(drop_status(session, 100.0, 1).values)
    truth = ticks[-1].telemetry
    assert float(values['angle_of_attack_deg']) == pytest.approx(
        truth.angle_of_attack_deg, abs=5e-5
    )
    assert float(values['sideslip_deg']) == pytest.approx(truth.sideslip_deg, abs=5e-5)
    assert 5.0 < truth.angle_of_attack_deg < 40.0 and math.isfinite(truth.sideslip_deg)
    point, _ = session_ticks({**RIGID, 'descent_model': 'point_mass'})
    keys = dict(drop_status(point, 100.0, 1).values)
    assert 'angle_of_attack_deg' not in keys and 'sideslip_deg' not in keys


def test_the_odometry_of_the_rigid_body_is_its_centre_of_mass():
    _, ticks = session_ticks(RIGID)
    last = ticks[-1]
    y = last.sample.body_state
    assert last.telemetry.odometry_position_m == (y[1], y[0], y[2])
    load = (last.telemetry.east_m, last.telemetry.north_m, last.telemetry.altitude_m)
    assert math.dist(load, last.telemetry.odometry_position_m) > 0.5  # W is 0.63 m below O
