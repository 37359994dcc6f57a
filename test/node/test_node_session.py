"""The pure modules beside opening_node, without a ROS graph: session, settings, descriptors."""

import dataclasses
import math

from node_helpers import PUBLISHED_ANGLE_REL, PUBLISHED_REL
import numpy as np
import oracle
from paths import REPO
import pytest
from rclpy.parameter import Parameter
import yaml

from parafoil_sim.model import stepper
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.kinematics import orientation_xyzw
from parafoil_sim.model.parameters import INPUT_SPECS, InputError, OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.stepper import opening_step_s
from parafoil_sim.node.deploy_client import build_parser, node_namespace_of, option_name
from parafoil_sim.node.drop_session import DropSession, predict
from parafoil_sim.node.drop_settings import DropSettings, WIND_PROFILE_NAMES
from parafoil_sim.node.parameters import as_doubles, declarations, NUMERIC_SPECS, refusal

EPOCH_NS = 1_700_000_000_123_456_789


@pytest.fixture(scope='module')
def reference():
    return simulate_drop(OpeningInputs())


def test_ticks_follow_the_offline_trajectory_at_irregular_wall_times(reference):
    settings = DropSettings(real_time_factor=5.0)
    session = DropSession(settings, wall_start_s=100.0, epoch_ns=EPOCH_NS)
    wall = 100.0
    for gap in [0.0, 0.013, 0.0005, 0.041, 0.02] * 40:
        wall += gap
        tick = session.tick(wall)
        t = tick.time_s
        assert t == pytest.approx(min((wall - 100.0) * 5.0, settings.end_time_s), abs=1e-12)
        # the offline trajectory to the accuracy docs/node.md claims (PUBLISHED_REL)
        v_ref, theta_ref, h_ref, _ = reference.state_at(t)
        sample = tick.sample
        assert sample.velocity_mps == pytest.approx(v_ref, rel=PUBLISHED_REL)
        assert sample.path_angle_rad == pytest.approx(theta_ref, rel=PUBLISHED_ANGLE_REL)
        assert sample.altitude_m == pytest.approx(h_ref, rel=PUBLISHED_REL)
        assert sample.opening_force_n == pytest.approx(reference.force_at(t), rel=PUBLISHED_REL)
        if tick.finished:
            break
    assert tick.finished and tick.phases == ('idle',)


def test_simulated_time_does_not_drift_after_late_ticks():
    settings = DropSettings(real_time_factor=2.0)
    session = DropSession(settings, wall_start_s=10.0, epoch_ns=0)
    session.tick(10.0)
    session.tick(10.5)  # on time, then a tick 0.3 s late, then on time again
    assert session.tick(11.3).time_s == pytest.approx(2.6)
    assert session.tick(11.35).time_s == pytest.approx(2.7)
    assert session.sim_time_s(9.0) == 0.0


def test_stamp_is_epoch_plus_simulated_time():
    session = DropSession(DropSettings(real_time_factor=5.0), 0.0, EPOCH_NS)
    first = session.tick(0.0)
    assert first.time_s == 0.0 and first.stamp_ns == EPOCH_NS
    later = session.tick(0.1)
    assert later.stamp_ns - EPOCH_NS == round(0.5 * 1e9)


def test_phases_in_order_even_when_one_tick_crosses_both_kinks():
    settings = DropSettings(real_time_factor=100.0, glide_duration_s=1.0)  # t_f2 1.486 s
    session = DropSession(settings, 0.0, 0)
    assert session.tick(0.0).phases == ('initial_inflation',)
    assert session.tick(0.005).phases == ()
    tick = session.tick(0.02)  # 2 s simulated: past t_f1 and t_f2
    assert tick.phases == ('filling', 'gliding') and not tick.finished
    tick = session.tick(1.0)
    assert tick.phases == ('idle',) and tick.finished
    assert tick.time_s == pytest.approx(settings.end_time_s)
    with pytest.raises(RuntimeError):
        session.tick(1.1)


def test_every_phase_is_reported_at_a_normal_rate():
    settings = DropSettings(real_time_factor=5.0)
    session = DropSession(settings, 0.0, 0)
    phases, wall = [], 0.0
    while not session.finished:
        tick = session.tick(wall)
        phases += tick.phases
        stage_phase = stepper.PHASE_OF_STAGE[tick.sample.stage]
        assert session.phase in (stage_phase, 'idle')
        wall += 0.01
    assert phases == ['initial_inflation', 'filling', 'gliding', 'idle']
    assert session.ticks == pytest.approx(settings.end_time_s / 5.0 / 0.01, abs=2)


def test_touchdown_ends_the_drop_with_landed():
    inputs = OpeningInputs(deploy_altitude_m=20.0, deploy_angle_deg=80.0)
    session = DropSession(DropSettings(inputs=inputs, real_time_factor=10.0), 0.0, 0)
    phases, wall = [], 0.0
    while not session.finished:
        phases += session.tick(wall).phases
        wall += 0.01
    assert phases[-1] == 'landed' and phases[0] == 'initial_inflation'
    assert session.phase == 'landed'
    reference = simulate_drop(inputs)
    assert reference.summary.landed
    assert session.time_s == pytest.approx(reference.summary.final_time_s, abs=1e-4)


def test_deployed_on_the_ground_lands_at_once():
    inputs = OpeningInputs(deploy_altitude_m=0.0, deploy_angle_deg=10.0)
    session = DropSession(DropSettings(inputs=inputs), 0.0, 0)
    tick = session.tick(0.0)
    assert tick.phases == ('initial_inflation', 'landed') and tick.finished


def test_abort_ends_the_drop():
    session = DropSession(DropSettings(), 0.0, 0)
    session.tick(0.0)
    assert session.abort() == 'aborted'
    assert session.finished and session.phase == 'aborted'


def test_a_non_finite_state_raises(monkeypatch):
    session = DropSession(DropSettings(), 0.0, 0)
    real = GuidedStepper.advance_to

    def broken(self, t_s):
        return dataclasses.replace(real(self, t_s), velocity_mps=math.nan)

    monkeypatch.setattr(GuidedStepper, 'advance_to', broken)
    with pytest.raises(FloatingPointError, match='not finite'):
        session.tick(0.0)


@pytest.mark.parametrize(
    ('values', 'names'),
    [
        ({'load_mass_kg': math.nan}, 'load_mass_kg'),
        ({'load_mass_kg': 0.0}, r'load_mass_kg = 0 kg is outside \[1, 20000\]'),
        ({'deploy_speed_mps': math.inf}, 'deploy_speed_mps'),
        ({'canopy_area_m2': 2000.5}, 'canopy_area_m2'),
        ({'real_time_factor': 0.0}, r'real_time_factor = 0 is outside \[0.01, 100\]$'),
        ({'update_rate_hz': math.nan}, 'update_rate_hz'),
        ({'glide_duration_s': -1.0}, 'glide_duration_s'),
        ({'frame_id': ' '}, 'frame_id'),
    ],
)
def test_settings_refuse_bad_values_naming_them(values, names):
    with pytest.raises(InputError, match=names):
        DropSettings.from_values(values)


def test_settings_snapshot_takes_every_value():
    values = {d.name: d.default for d in declarations()}
    values.update(load_mass_kg=150.0, real_time_factor=7.0, frame_id='odom', publish_clock=True)
    values['not_a_parameter'] = 1.0  # e.g. use_sim_time: ignored
    settings = DropSettings.from_values(values)
    assert settings.inputs.load_mass_kg == 150.0 and settings.real_time_factor == 7.0
    assert settings.frame_id == 'odom' and settings.publish_clock is True
    assert settings.end_time_s == pytest.approx(settings.inputs.t_f2_s + 10.0)


def test_prediction_reply_is_the_contract_text(reference):
    prediction = predict(DropSettings())
    assert prediction.reply() == (
        'deployed: peak opening force 8655.0 N at 0.364 s; t_f1 1.093 s; t_f2 1.486 s'
    )
    assert prediction.peak_force_n == reference.summary.peak_force_n


def test_opening_step_is_short_for_short_stages_and_capped():
    assert opening_step_s(OpeningInputs()) == stepper.MAX_STEP_S
    quick = OpeningInputs(deploy_speed_mps=300.0, lambda_initial=0.5, canopy_area_m2=10.0)
    assert opening_step_s(quick) == pytest.approx(quick.t_f1_s / stepper.STEPS_PER_STAGE)
    assert stepper.MIN_STEP_S <= opening_step_s(quick) < stepper.MAX_STEP_S


def test_short_stages_still_follow_the_offline_model():
    inputs = OpeningInputs(deploy_speed_mps=120.0, load_mass_kg=2000.0, lambda_initial=1.0)
    reference = simulate_drop(inputs, glide_duration_s=1.0)
    session = DropSession(DropSettings(inputs=inputs, glide_duration_s=1.0), 0.0, 0)
    wall = 0.0
    while not session.finished:
        tick = session.tick(wall)
        force = reference.force_at(tick.time_s)
        assert tick.sample.opening_force_n == pytest.approx(force, rel=1e-5)
        wall += 0.0037


def _rotate(q, v):
    """v rotated by the unit quaternion q = (x, y, z, w): q v q* (Hamilton product)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


@pytest.mark.parametrize('heading_deg', [0.0, 90.0, 235.0])
@pytest.mark.parametrize('bank_deg', [0.0, 25.0, -40.0])
def test_orientation_is_heading_path_angle_bank_in_enu(heading_deg, bank_deg):
    """parafoil x along the air velocity, z along the lift, y to the left, in ENU map."""
    psi, theta, phi = math.radians(heading_deg), math.radians(30.0), math.radians(bank_deg)
    q = orientation_xyzw(psi, theta, phi)
    assert sum(c * c for c in q) == pytest.approx(1.0)
    along = [math.cos(theta) * math.sin(psi), math.cos(theta) * math.cos(psi), -math.sin(theta)]
    assert _rotate(q, [1, 0, 0]) == pytest.approx(along, abs=1e-12)
    right = np.array([math.cos(psi), -math.sin(psi), 0.0])  # horizontal, right of the heading
    up_normal = np.cross(right, along)
    lift = math.cos(phi) * up_normal + math.sin(phi) * right  # tilted right by the bank
    assert _rotate(q, [0, 0, 1]) == pytest.approx(lift, abs=1e-12)
    # a positive bank puts the right wing down: the body's left (+y) axis goes up
    assert np.sign(_rotate(q, [0, 1, 0])[2]) == np.sign(round(bank_deg))


def test_descriptors_come_from_the_model_list():
    by_name = {d.name: d for d in declarations()}
    assert [s.name for s in INPUT_SPECS] == list(by_name)[: len(INPUT_SPECS)]
    assert {'update_rate_hz', 'real_time_factor', 'glide_duration_s'} <= set(by_name)
    assert {'publish_clock', 'frame_id'} <= set(by_name)
    for spec in NUMERIC_SPECS:
        declaration = by_name[spec.name]
        descriptor = declaration.descriptor
        assert declaration.default == spec.default
        assert descriptor.description.endswith(f', {spec.unit_label}')
        # The bound is text, not a FloatingPointRange (docs/node.md, "Parameters").
        assert list(descriptor.floating_point_range) == []
        assert descriptor.additional_constraints.startswith(
            f'allowed {spec.with_unit(spec.bound_text())};'
        )
        assert ' 1;' not in descriptor.additional_constraints
    speed = by_name['deploy_speed_mps'].descriptor
    assert '[10, 300] m/s' in speed.additional_constraints
    ratio = by_name['lambda_initial'].descriptor
    assert ratio.description.endswith(', dimensionless')
    assert ratio.additional_constraints.startswith('allowed [0.5, 50];')


def test_integers_become_doubles_and_refusals_are_the_model_words():
    converted = as_doubles(
        [Parameter('load_mass_kg', value=250), Parameter('publish_clock', value=True)]
    )
    assert converted[0].type_ == Parameter.Type.DOUBLE and converted[0].value == 250.0
    assert converted[1].type_ == Parameter.Type.BOOL
    assert refusal(converted) is None
    assert refusal([Parameter('deploy_speed_mps', value=301.0)]) == (
        'deploy_speed_mps = 301 m/s is outside [10, 300] m/s'
    )
    assert refusal([Parameter('lambda_initial', value=0.0)]) == (
        'lambda_initial = 0 is outside [0.5, 50]'
    )
    assert refusal([Parameter('frame_id', value=' ')]) is not None


def test_yaml_defaults_equal_the_declarations():
    document = yaml.safe_load((REPO / 'config' / 'opening_node.yaml').read_text())
    assert list(document) == ['/**/parafoil_opening']
    values = document['/**/parafoil_opening']['ros__parameters']
    expected = {d.name: d.default for d in declarations() if d.name not in WIND_PROFILE_NAMES}
    # NaN (no target) is not equal to itself: compared as NaN
    nan = [name for name, value in expected.items() if value != value]
    assert sorted(nan) == ['target_latitude_deg', 'target_longitude_deg']
    for name in nan:
        assert math.isnan(values.pop(name)), name
        del expected[name]
    assert values == expected
    assert all(isinstance(values[s.name], float) for s in NUMERIC_SPECS)
    # the empty wind profile (a params file cannot hold []) is a commented example
    text = (REPO / 'config' / 'opening_node.yaml').read_text()
    assert all(f'    # {name}: [' in text for name in WIND_PROFILE_NAMES)
    assert all(d.default == [] for d in declarations() if d.name in WIND_PROFILE_NAMES)


def test_deploy_client_options_and_names():
    assert option_name('deploy_angle_deg') == '--deploy-angle-deg'
    options = build_parser().parse_args(
        ['--load-mass-kg', '150', '--deploy-angle-deg', '-5', '--wait', '--timeout-s', '2']
    )
    assert options.load_mass_kg == 150.0 and options.deploy_angle_deg == -5.0
    assert options.wait and options.timeout_s == 2.0 and options.canopy_area_m2 is None
    assert options.node == 'parafoil_opening'
    assert node_namespace_of('/parafoil/parafoil_opening') == '/parafoil/'
    assert node_namespace_of('/parafoil_opening') == '/'
    assert node_namespace_of('parafoil_opening') == ''
    assert node_namespace_of('/a/b/parafoil_opening') == '/a/b/'


def test_a_landing_is_summarised_for_the_log_and_diagnostics():
    """A drop from 60 m lands: the summary is the last tick's touchdown, in /diagnostics too."""
    from parafoil_sim.node.health import drop_status

    settings = DropSettings.from_values(
        {'deploy_altitude_m': 60.0, 'glide_duration_s': 100.0, 'update_rate_hz': 100.0}
    )
    session = DropSession(settings, 0.0, 0)
    wall = 0.0
    while not session.finished:
        tick = session.tick(wall)
        wall += 0.01
    assert session.phase == 'landed' and tick.sample.altitude_m == 0.0
    landing = session.landing
    assert landing.time_s == tick.time_s < settings.end_time_s
    assert landing.north_m == pytest.approx(tick.sample.north_m) and landing.east_m == 0.0
    assert landing.vertical_speed_mps < 0.0 and landing.ground_speed_mps > 0.0
    assert landing.heading_deg == 0.0 and landing.miss_m is None
    values = dict(drop_status(session, wall, 1).values)
    assert float(values['landing_north_m']) == pytest.approx(landing.north_m, abs=1e-6)
    assert 'landed at t = ' in landing.text()


#: A reefed drop (docs/model.md, "The reefed stage"): the validation case held 3 s at a tenth.
REEFED = {'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}
REEFED_PHASES = ['initial_inflation', 'reefed', 'disreef', 'filling', 'gliding']


@pytest.fixture(scope='module')
def reefed_reference():
    from parafoil_sim.model.solver_outputs import solver_outputs

    result = simulate_drop(OpeningInputs(**REEFED), glide_duration_s=1.0)
    return result, solver_outputs(result, glide_duration_s=1.0)


def test_a_reefed_drop_at_500_hz_passes_its_phases_in_order_and_its_peak(reefed_reference):
    """Every phase in flight order, the largest force within 1 % of the solver's peak, the
    states the offline trajectory's, the end at the flown t_f2 plus the glide."""
    result, out = reefed_reference
    settings = DropSettings(inputs=OpeningInputs(**REEFED), update_rate_hz=500.0,
                            glide_duration_s=1.0)  # fmt: skip
    assert settings.opening_phases == tuple(REEFED_PHASES)
    session = DropSession(settings, 0.0, 0)
    assert math.isinf(session.end_time_s)  # t_f2 unknown before disreef
    phases, wall = [], 0.0
    while not session.finished:
        tick = session.tick(wall)
        phases += tick.phases
        t = tick.time_s
        assert tick.sample.opening_force_n == pytest.approx(result.force_at(t), rel=1e-6), t
        assert tick.sample.velocity_mps == pytest.approx(result.state_at(t)[0], rel=1e-6), t
        wall += settings.period_s
    assert phases == [*REEFED_PHASES, 'idle']
    assert session.largest_force_n == pytest.approx(out.peak_force_n, rel=1e-2)
    assert session.end_time_s == pytest.approx(result.summary.t_f2_s + 1.0, abs=1e-6)
    assert tick.time_s == session.end_time_s


def test_a_tick_across_disreef_ends_the_drop_at_its_flown_end(reefed_reference):
    """One tick from the reefed stage past t_f2 + the glide: every phase, and the state at
    exactly the end (the end is known only once the drop reaches disreef)."""
    result, _ = reefed_reference
    settings = DropSettings(inputs=OpeningInputs(**REEFED), real_time_factor=100.0,
                            glide_duration_s=1.0)  # fmt: skip
    session = DropSession(settings, 0.0, 0)
    assert session.tick(0.0).phases == ('initial_inflation',)
    assert session.tick(0.02).phases == ('reefed',)  # 2 s
    tick = session.tick(0.5)  # 50 s simulated
    assert tick.phases == ('disreef', 'filling', 'gliding', 'idle') and tick.finished
    assert tick.time_s == pytest.approx(result.summary.t_f2_s + 1.0, abs=1e-6)


def test_a_reefed_drop_landing_while_reefed_lands_with_its_phases():
    inputs = OpeningInputs(reefing_drag_area_ratio=0.02, reefing_duration_s=20.0,
                           deploy_altitude_m=150.0)  # fmt: skip
    session = DropSession(DropSettings(inputs=inputs, real_time_factor=20.0), 0.0, 0)
    phases, wall = [], 0.0
    while not session.finished:
        phases += session.tick(wall).phases
        wall += 0.01
    assert phases == ['initial_inflation', 'reefed', 'landed']
    reference = simulate_drop(inputs)
    assert session.time_s == pytest.approx(reference.summary.final_time_s, abs=1e-4)


def test_the_reply_and_diagnostics_give_the_reefed_and_disreef_peaks(reefed_reference):
    from parafoil_sim.node.health import drop_status

    _, out = reefed_reference
    plain = predict(DropSettings())
    assert plain.reefed_peak_force_n is None and 'reefed' not in plain.reply()
    assert 'reefed_peak_force_n' not in dict(drop_status(None, 0.0, 0, prediction=plain).values)
    settings = DropSettings(inputs=OpeningInputs(**REEFED))
    prediction = predict(settings)
    assert prediction.reply() == (
        f'deployed: peak opening force {out.peak_force_n:.1f} N at {out.peak_time_s:.3f} s;'
        f' t_f1 {settings.inputs.t_f1_s:.3f} s; t_f2 {prediction.t_f2_s:.3f} s;'
        f' reefed peak {out.reefed_peak_force_n:.1f} N at {out.reefed_peak_time_s:.3f} s;'
        f' disreef peak {out.disreef_peak_force_n:.1f} N at {out.disreef_peak_time_s:.3f} s'
    )
    # against the oracle (test/oracle.py, its own RK4 of the law): 0.1 %, 1 ms
    expected = oracle.reefed(REEFED, dt=1e-3, glide_s=1.0)
    peaks = {
        'reefed': (prediction.reefed_peak_force_n, prediction.reefed_peak_time_s),
        'disreef': (prediction.disreef_peak_force_n, prediction.disreef_peak_time_s),
    }
    for key, (force, time) in peaks.items():
        assert force == pytest.approx(expected[key][0], rel=1e-3), key
        assert abs(time - expected[key][1]) <= 1e-3, key
    assert abs(prediction.t_f2_s - expected['t_f2']) <= 1e-3
    values = dict(drop_status(DropSession(settings, 0.0, 0), 0.0, 0, prediction=prediction).values)
    assert float(values['reefed_peak_force_n']) == pytest.approx(out.reefed_peak_force_n)
    assert float(values['reefed_peak_time_s']) == pytest.approx(out.reefed_peak_time_s)
    assert float(values['disreef_peak_force_n']) == pytest.approx(out.disreef_peak_force_n)
    assert float(values['disreef_peak_time_s']) == pytest.approx(out.disreef_peak_time_s)
    landed = predict(DropSettings.from_values(
        {'reefing_drag_area_ratio': 0.02, 'reefing_duration_s': 20.0, 'deploy_altitude_m': 150.0}
    ))  # fmt: skip
    assert landed.t_f2_s is None and landed.disreef_peak_force_n is None
    assert 't_f2 not reached; reefed peak ' in landed.reply() and 'disreef' not in landed.reply()
    values = dict(drop_status(None, 0.0, 0, prediction=landed).values)
    assert 'reefed_peak_force_n' in values and 'disreef_peak_force_n' not in values
