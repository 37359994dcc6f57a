"""The reefed stage (opening_stages.md): its refusals, the oracle, the limits, the outputs.

A reefing line holds the canopy at r A for t_r after the initial inflation, then lets it
open: the four-part law of the spec, with the disreef inflation and the filling timed by
the speed at disreef v(t_r1). Checked against independent values: the oracle of
test/oracle.py (its own RK4 of the spec's law, sharing no code), the limit t_r -> 0 (the
paper's two stages with r A as the spread area), and the defaults (no reefed stage: the
numbers of the paper's model to the bit). Tolerances: the contract's 0.1 % for forces and
1 ms for times.
"""

import functools
import math
import os
import subprocess

import numpy as np
import oracle
import pytest

from parafoil_sim.model import compiled, dynamics, guided_stepper, OpeningInputs, simulate_drop
from parafoil_sim.model.atmosphere import G0_MPS2
from parafoil_sim.model.batch import drop_outputs, peak_forces
from parafoil_sim.model.dynamics import Stage
from parafoil_sim.model.guided import BrakeSchedule, GuidedInputs, WindProfile
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import InputError
from parafoil_sim.model.solver_outputs import (
    DISREEF_PEAK_STAGES,
    REEFED_PEAK_STAGES,
    solver_outputs,
)
from parafoil_sim.model.stepper import OpeningStepper, phase_of

REEFED = {'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}
PEAKS = ('reefed_peak_force_n', 'reefed_peak_time_s', 'disreef_peak_force_n',
         'disreef_peak_time_s')  # fmt: skip
#: The window after full opening: the peaks all lie in the opening.
GLIDE_S = 0.5

#: Reefed drops over the input box: the issue's case (the disreef peak the larger), a short
#: reefed stage with a late law (n = 2), a heavy steep drop held long, a fast start (n < 1:
#: graded grids in both inflations), one whose reefed stage peaks inside the initial
#: inflation (a large r), and one that lands while reefed (no disreef peak).
CASES = {
    'validation, 10 % for 3 s': REEFED,
    'short, n = 2': {'reefing_drag_area_ratio': 0.3, 'reefing_duration_s': 0.5,
                     'inflation_exponent': 2.0, 'lambda_disreef': 2.0},
    'heavy, steep, held 6 s': {'load_mass_kg': 1500.0, 'canopy_area_m2': 200.0,
                               'deploy_speed_mps': 70.0, 'deploy_angle_deg': 40.0,
                               'reefing_drag_area_ratio': 0.05, 'reefing_duration_s': 6.0,
                               'deploy_altitude_m': 3000.0},
    'fast start, n = 0.5': {'reefing_drag_area_ratio': 0.08, 'reefing_duration_s': 2.0,
                            'inflation_exponent': 0.5, 'lambda_disreef': 8.0},
    'large r': {'reefing_drag_area_ratio': 0.6, 'reefing_duration_s': 1.0,
                'lambda_initial': 12.0, 'deploy_speed_mps': 60.0},
    'lands while reefed': {'reefing_drag_area_ratio': 0.02, 'reefing_duration_s': 20.0,
                           'deploy_altitude_m': 150.0},
}  # fmt: skip

#: The contract: peaks to 0.1 %, times to 1 ms.
FORCE_REL, TIME_S = 1e-3, 1e-3


@functools.cache
def _oracle(name):
    return oracle.reefed(CASES[name], dt=1e-3, glide_s=GLIDE_S)


@functools.cache
def _solver(name):
    result = simulate_drop(OpeningInputs(**CASES[name]), glide_duration_s=GLIDE_S)
    return result, solver_outputs(result, glide_duration_s=GLIDE_S)


@functools.cache
def _batch():
    names = tuple(sorted({k for values in CASES.values() for k in values}))
    base = OpeningInputs()
    x = np.array([[values.get(k, getattr(base, k)) for k in names] for values in CASES.values()])
    return drop_outputs(x, names=names, glide_duration_s=GLIDE_S), peak_forces(
        x, names=names, glide_duration_s=GLIDE_S
    )


def _check(name, peak, reefed, disreef):
    """Each ``(F, t)`` against the oracle's (None where it has none)."""
    expected = _oracle(name)
    for key, got in (('peak', peak), ('reefed', reefed), ('disreef', disreef)):
        want = expected[key]
        if want is None:
            assert got is None, (name, key)
            continue
        assert got[0] == pytest.approx(want[0], rel=FORCE_REL), (name, key)
        assert abs(got[1] - want[1]) <= TIME_S, (name, key)


def _pair(values, force, time):
    return None if values[force] is None else (values[force], values[time])


@pytest.mark.parametrize('name', CASES)
def test_solver_agrees_with_the_oracle(name):
    result, out = _solver(name)
    values = out.as_dict()
    _check(name, (out.peak_force_n, out.peak_time_s),
           _pair(values, *PEAKS[:2]), _pair(values, *PEAKS[2:]))  # fmt: skip
    t_f2 = _oracle(name)['t_f2']
    if t_f2 is None:
        assert result.summary.t_f2_s is None and result.summary.landed
    else:  # timed by the speed at disreef
        assert abs(result.summary.t_f2_s - t_f2) <= TIME_S


@pytest.mark.parametrize('k,name', list(enumerate(CASES)))
def test_batch_agrees_with_the_oracle(k, name):
    many, peaks = _batch()
    values = {n: float(many.column(n)[k]) for n in ('peak_force_n', 'peak_time_s', *PEAKS)}
    values = {n: None if math.isnan(v) else v for n, v in values.items()}
    _check(name, (values['peak_force_n'], values['peak_time_s']),
           _pair(values, *PEAKS[:2]), _pair(values, *PEAKS[2:]))  # fmt: skip
    # the peak's own kernel gives the same peak, to the bit
    assert peaks.peak_force_n[k] == many.column('peak_force_n')[k]
    assert peaks.peak_time_s[k] == many.column('peak_time_s')[k]


@pytest.mark.parametrize('name', CASES)
def test_stepper_agrees_with_the_oracle(name):
    """The stepper (the node's engine) sampled every ms and on the oracle's peak times."""
    inputs = OpeningInputs(**CASES[name])
    expected = _oracle(name)
    end = _solver(name)[0].summary.final_time_s
    times = set(np.arange(0.0, end, 1e-3).tolist())
    times |= {expected[k][1] for k in ('peak', 'reefed', 'disreef') if expected[k] is not None}
    stepper = OpeningStepper(inputs, step_s=1e-3)
    best = {'peak': None, 'reefed': None, 'disreef': None}
    pairs = {'reefed': (Stage.INITIAL_INFLATION, Stage.REEFED),
             'disreef': (Stage.DISREEF, Stage.FILLING)}  # fmt: skip
    for t in sorted(times):
        sample = stepper.advance_to(t)
        if sample.landed and sample.time_s < t:
            break
        here = (sample.opening_force_n, sample.time_s)
        for key in best:
            if key != 'peak' and sample.stage not in pairs[key]:
                continue
            if best[key] is None or here[0] > best[key][0]:
                best[key] = here
    _check(name, best['peak'], best['reefed'], best['disreef'])


def _guided_stepper_peaks(stepper, times):
    """The largest opening force at ``times`` of a guided stepper, overall and in each pair."""
    best = {'peak': None, 'reefed': None, 'disreef': None}
    pairs = {'reefed': (Stage.INITIAL_INFLATION, Stage.REEFED),
             'disreef': (Stage.DISREEF, Stage.FILLING)}  # fmt: skip
    for t in sorted(times):
        sample = stepper.advance_to(t)
        if sample.landed and sample.time_s < t:
            break
        here = (sample.opening_force_n, sample.time_s)
        for key in best:
            if key != 'peak' and sample.stage not in pairs[key]:
                continue
            if best[key] is None or here[0] > best[key][0]:
                best[key] = here
    return best


@pytest.mark.parametrize('name', CASES)
def test_guided_stepper_agrees_with_the_oracle(name):
    """The guided stepper (the node's plant) in still air, every ms and on the oracle's peak
    times: its peaks and t_f2 (timed at disreef from its own airspeed) as the oracle's."""
    inputs = OpeningInputs(**CASES[name])
    expected = _oracle(name)
    end = _solver(name)[0].summary.final_time_s
    times = set(np.arange(0.0, end, 1e-3).tolist())
    times |= {expected[k][1] for k in ('peak', 'reefed', 'disreef') if expected[k] is not None}
    stepper = GuidedStepper(inputs, step_s=1e-3)
    assert math.isinf(stepper.t_f2_s)  # unknown before disreef
    best = _guided_stepper_peaks(stepper, times)
    _check(name, best['peak'], best['reefed'], best['disreef'])
    if expected['t_f2'] is None:  # landed while reefed
        assert stepper.advance_to(end + 1.0).landed and math.isinf(stepper.t_f2_s)
    else:
        assert abs(stepper.t_f2_s - expected['t_f2']) <= TIME_S


def test_guided_stepper_agrees_with_the_guided_solver_in_a_wind_profile():
    """A reefed drop in a sheared wind with a brake schedule: the guided stepper's states, its
    peaks and its t_f2 as the guided solver's (solve_ivp, rtol 1e-10)."""
    inputs = OpeningInputs(**REEFED, deploy_altitude_m=900.0)
    profile = WindProfile((0.0, 400.0, 800.0), (2.0, 6.0, 3.0), (1.0, -3.0, 4.0))
    guided = GuidedInputs(track_heading_deg=30.0, wind_profile=profile)
    brakes = BrakeSchedule((9.0, 14.0), (0.3, 0.0), (0.7, 0.5))
    flight = solve_guided(inputs, guided, brakes, glide_duration_s=10.0)
    samples = guided_stepper.fly(inputs, guided, brakes, 10.0, output_step_s=1e-3)
    assert samples[-1].time_s == pytest.approx(flight.end_s, abs=1e-9)
    assert abs(flight.constants.t_f2_s - (samples[-1].time_s - 10.0)) <= 1e-9
    for sample in samples[::97]:
        y = flight.state(sample.time_s)
        assert sample.velocity_mps == pytest.approx(y[0], rel=1e-6), sample.time_s
        assert sample.path_angle_rad == pytest.approx(y[1], abs=1e-6), sample.time_s
        assert sample.heading_rad == pytest.approx(y[2], abs=1e-6), sample.time_s
        assert sample.altitude_m == pytest.approx(y[3], abs=1e-3), sample.time_s
        assert math.dist((sample.east_m, sample.north_m), y[4:6]) < 1e-2, sample.time_s
        force = flight.force(sample.time_s)[1]
        assert sample.opening_force_n == pytest.approx(force, rel=1e-6), sample.time_s
    stages = [s.stage for s in samples]
    changes = [b for a, b in zip(stages, stages[1:], strict=False) if a != b]
    assert [stages[0], *changes] == list(Stage)
    for key, pair in (('reefed', REEFED_PEAK_STAGES), ('disreef', DISREEF_PEAK_STAGES)):
        best = max((s for s in samples if s.stage in pair), key=lambda s: s.opening_force_n)
        grid = np.linspace(best.time_s - 2e-3, best.time_s + 2e-3, 401)
        solved = max(flight.force(float(t))[1] for t in grid)
        assert best.opening_force_n == pytest.approx(solved, rel=FORCE_REL), key


def test_the_guided_stepper_flies_the_stages_in_order_and_its_truth_follows():
    """Guided stepper: the five stages in order (t_f1 in reefed, t_r1 in disreef); from
    disreef on its kinematics read the flown t_d and t_f2: in still air and level wings the
    drag is M (g sin(theta) - dv/dt), in every stage."""
    inputs = OpeningInputs(**REEFED)
    stepper = GuidedStepper(inputs, step_s=1e-3)
    seen, checked = [], set()
    for t in np.arange(0.0, 9.0, 0.01):
        sample = stepper.advance_to(float(t))
        if not seen or seen[-1] != sample.stage:
            seen.append(sample.stage)
        truth = stepper.kinematics.at(sample)
        drag = inputs.total_mass_kg * (
            G0_MPS2 * math.sin(sample.path_angle_rad) - sample.acceleration_mps2
        )
        assert truth.drag_n == pytest.approx(drag, rel=1e-9, abs=1e-6), t
        checked.add(sample.stage)
    assert seen == list(Stage) and checked == set(Stage)
    assert [str(phase_of(s, False)) for s in seen] == [
        'initial_inflation',
        'reefed',
        'disreef',
        'filling',
        'gliding',
    ]
    fresh = GuidedStepper(inputs, step_s=1e-3)
    assert fresh.advance_to(inputs.t_f1_s).stage == Stage.REEFED  # t_f1 belongs to reefed
    t_r1 = _solver('validation, 10 % for 3 s')[0].segments[1].t_end_s
    assert fresh.advance_to(t_r1).stage == Stage.DISREEF  # t_r1 to disreef
    assert fresh.t_f2_s == pytest.approx(_oracle('validation, 10 % for 3 s')['t_f2'], abs=1e-9)


def test_the_flight_loop_ends_a_reefed_drop_at_its_flown_t_f2():
    """The one flight loop (node and offline closed loop): its t_f2 is infinite until disreef,
    then the flown one; the closed loop ends the drop at t_f2 + the glide."""
    from parafoil_sim.flight_loop import Flight
    from parafoil_sim.guidance.flight import fly_guided
    from parafoil_sim.guidance.homing import BrakeCommand

    class Hold:
        def update(self, readings):
            return BrakeCommand(0.1, 0.2)

    inputs = OpeningInputs(**REEFED)
    t_f2 = _oracle('validation, 10 % for 3 s')['t_f2']
    flight = Flight(inputs)
    assert math.isinf(flight.t_f2_s)
    flight.step(1.0, 0)
    assert math.isinf(flight.t_f2_s)
    flight.step(5.0, 1)
    assert abs(flight.t_f2_s - t_f2) <= TIME_S
    result = fly_guided(inputs, Hold(), glide_duration_s=2.0)
    assert not result.final.landed
    assert result.final.time_s == pytest.approx(flight.t_f2_s + 2.0, abs=1e-9)


def test_the_rigid_body_flies_after_a_reefed_stage():
    """It starts at the flown t_f2 (known at disreef) from the point mass's state there, and
    flies on as the rigid-body oracle does from that state (make_plant refused it before)."""
    import rigid_body_oracle

    from parafoil_sim.model.plant import make_plant

    inputs = OpeningInputs(**REEFED)
    plant = make_plant(inputs, GuidedInputs(), 1e-3, 'rigid_body')
    assert math.isinf(plant.t_f2_s)  # until disreef
    point_mass = GuidedStepper(inputs, GuidedInputs(), 1e-3)
    point_mass.advance_to(point_mass.kinematics.constants.t_r1_s)
    t_f2 = point_mass.t_f2_s
    assert abs(t_f2 - _oracle('validation, 10 % for 3 s')['t_f2']) <= TIME_S
    at_f2 = point_mass.advance_to(t_f2)
    assert plant.advance_to(t_f2) == at_f2  # the opening is the point mass's, to the bit
    assert plant.t_f2_s == t_f2
    end = plant.advance_to(t_f2 + 20.0)
    v, theta = at_f2.velocity_mps, at_f2.path_angle_rad
    x0 = np.zeros(12)
    x0[:3] = at_f2.north_m, at_f2.east_m, -at_f2.altitude_m
    x0[5], x0[6], x0[8] = at_f2.heading_rad, v * math.cos(theta), v * math.sin(theta)
    _, x, _, _ = rigid_body_oracle.fly(inputs.as_dict(), x0, t_f2, t_f2 + 20.0)
    assert not end.landed and end.time_s == t_f2 + 20.0
    position = (end.north_m, end.east_m, -end.altitude_m)
    assert np.max(np.abs(np.array(position) - x[:3])) < 1e-3  # the contract's 0.1 m, and less


def test_the_oracle_resolves_its_own_peaks():
    """The oracle at half its step moves its figures far less than the tolerances."""
    values = CASES['fast start, n = 0.5']
    fine, coarse = oracle.reefed(values, dt=5e-4, glide_s=GLIDE_S), _oracle('fast start, n = 0.5')
    for key in ('peak', 'reefed', 'disreef'):
        assert abs(fine[key][0] - coarse[key][0]) < 1e-2 * FORCE_REL * fine[key][0], key
        assert abs(fine[key][1] - coarse[key][1]) < 1e-2 * TIME_S, key


def test_the_stages_come_in_order_with_their_phases():
    """Stepper: initial inflation, reefed from t_f1, disreef from t_r1, filling, gliding."""
    from parafoil_sim.model.stepper import phase_of

    inputs = OpeningInputs(**REEFED)
    stepper = OpeningStepper(inputs, step_s=1e-3)
    seen = []
    for t in np.arange(0.0, 9.0, 0.01):
        stage = stepper.advance_to(float(t)).stage
        if not seen or seen[-1] != stage:
            seen.append(stage)
    assert seen == [Stage.INITIAL_INFLATION, Stage.REEFED, Stage.DISREEF, Stage.FILLING,
                    Stage.FULLY_OPEN]  # fmt: skip
    assert [str(phase_of(s, False)) for s in seen] == [
        'initial_inflation',
        'reefed',
        'disreef',
        'filling',
        'gliding',
    ]
    fresh = OpeningStepper(inputs, step_s=1e-3)
    assert fresh.advance_to(inputs.t_f1_s).stage == Stage.REEFED  # t_f1 belongs to reefed
    assert fresh.advance_to(fresh.t_r1_s).stage == Stage.DISREEF  # t_r1 to disreef
    assert fresh.t_f2_s == pytest.approx(_oracle('validation, 10 % for 3 s')['t_f2'], abs=1e-9)


def test_a_vanishing_reefed_stage_is_the_unreefed_law_with_r_a_as_spread_area():
    """t_r -> 0: up to t_f1 the reefed law is the paper's with (CA)_D,2 = r A, to the bit, and
    the reefed peak tends to that drop's largest force of its initial inflation."""
    r = 0.3
    reefed = simulate_drop(OpeningInputs(reefing_drag_area_ratio=r, reefing_duration_s=1e-9),
                           glide_duration_s=GLIDE_S)  # fmt: skip
    plain = simulate_drop(OpeningInputs(drag_area_spread_ratio=r), glide_duration_s=GLIDE_S)
    first, other = reefed.segments[0], plain.segments[0]
    assert first.stage == other.stage == Stage.INITIAL_INFLATION
    assert first.t_end_s == other.t_end_s
    assert np.array_equal(first.step_state, other.step_state)
    assert reefed.segment_peaks[0] == plain.segment_peaks[0]
    out = solver_outputs(reefed, glide_duration_s=GLIDE_S)
    assert out.reefed_peak_force_n == pytest.approx(plain.segment_peaks[0][1], rel=1e-9)
    assert out.reefed_peak_time_s == pytest.approx(plain.segment_peaks[0][0], abs=1e-9)
    # and the batch's reefed peak tends to the same
    x = np.array([[r, 1e-9]])
    many = drop_outputs(x, names=('reefing_drag_area_ratio', 'reefing_duration_s'))
    assert float(many.column('reefed_peak_force_n')[0]) == pytest.approx(
        plain.segment_peaks[0][1], rel=FORCE_REL
    )


def test_the_reefed_peak_in_its_initial_inflation_is_the_closed_form(monkeypatch):
    """g = 0, theta_k = 0, (CA)_D,1 ~ 0, n = 1, inflating to r A: v = 0.75 v_k at the peak and
    F_max t_peak = 0.375 m_w v_k (check 1 of opening_model.md, whatever the final area)."""
    monkeypatch.setattr(dynamics, 'G0_MPS2', 0.0)
    inputs = OpeningInputs(deploy_angle_deg=0.0, drag_area_initial_ratio=1e-12,
                           lambda_initial=40.0, reefing_drag_area_ratio=0.4,
                           reefing_duration_s=0.5)  # fmt: skip
    result = simulate_drop(inputs, glide_duration_s=0.0, engine=compiled.plain_python())
    out = solver_outputs(result, glide_duration_s=0.0)
    assert out.reefed_peak_time_s < inputs.t_f1_s  # inside the initial inflation
    product = out.reefed_peak_force_n * out.reefed_peak_time_s
    m_w, v_k = inputs.load_mass_kg, inputs.deploy_speed_mps
    assert product / (m_w * v_k) == pytest.approx(0.375, rel=1e-3)
    assert result.state_at(out.reefed_peak_time_s)[0] == pytest.approx(0.75 * v_k, rel=1e-3)


def test_without_a_reefed_stage_every_number_is_unchanged_to_the_bit():
    """lambda_disreef without a reefed stage changes nothing; the outputs are null/NaN."""
    plain, other = OpeningInputs(), OpeningInputs(lambda_disreef=40.0)
    a, b = simulate_drop(plain), simulate_drop(other)
    assert a.summary == b.summary
    for column in ('time_s', 'velocity_mps', 'altitude_m', 'opening_force_n', 'stage'):
        assert np.array_equal(getattr(a, column), getattr(b, column)), column
    out = solver_outputs(a)
    assert all(getattr(out, name) is None for name in PEAKS)
    one, two = OpeningStepper(plain), OpeningStepper(other)
    assert one.advance_to(5.0) == two.advance_to(5.0)
    x = np.array([[5.0], [40.0]])
    many = drop_outputs(x, names=('lambda_disreef',))
    assert many.column('peak_force_n')[0] == many.column('peak_force_n')[1]
    assert many.column('peak_time_s')[0] == many.column('peak_time_s')[1]
    for name in PEAKS:
        assert many.undefined(name).all()


@pytest.mark.parametrize(
    'values,message',
    [
        (
            {'reefing_drag_area_ratio': 0.1},
            'reefing_drag_area_ratio = 0.1 needs a reefing_duration_s > 0',
        ),
        ({'reefing_duration_s': 3.0}, 'reefing_duration_s = 3 s needs a reefing_drag_area_ratio'),
        (
            {**REEFED, 'reefing_drag_area_ratio': 0.8},
            'reefing_drag_area_ratio = 0.8 is not strictly between drag_area_initial_ratio = '
            '0.00333333 and drag_area_spread_ratio = 0.8',
        ),
        (
            {**REEFED, 'reefing_drag_area_ratio': 0.002},
            'reefing_drag_area_ratio = 0.002 is not strictly between',
        ),
        ({**REEFED, 'reefing_duration_s': 121.0}, r'reefing_duration_s = 121 s is outside'),
        ({**REEFED, 'lambda_disreef': 0.4}, r'lambda_disreef = 0.4 is outside \[0.5, 50\]'),
    ],
)
def test_a_reefed_stage_the_contract_refuses_is_refused(values, message):
    with pytest.raises(InputError, match=message):
        OpeningInputs(**values)


def test_a_reefed_stage_within_the_contract_is_taken():
    inputs = OpeningInputs(**REEFED, lambda_disreef=2.0)
    assert (inputs.reefing_drag_area_ratio, inputs.reefing_duration_s) == (0.1, 3.0)
    # the spread ratio moved above r: r is judged against the drop's own ratios
    assert OpeningInputs(**{**REEFED, 'reefing_drag_area_ratio': 0.9},
                         drag_area_spread_ratio=1.0).reefing_drag_area_ratio == 0.9  # fmt: skip


def test_the_batch_refuses_a_bad_reefed_row_naming_it():
    names = ('reefing_drag_area_ratio', 'reefing_duration_s', 'drag_area_spread_ratio')
    x = np.array([[0.1, 3.0, 0.8], [0.0, 0.0, 0.8], [0.1, 3.0, 0.05]])
    with pytest.raises(InputError, match='row 2: reefing_drag_area_ratio = 0.1 is not strictly'):
        peak_forces(x, names=names)
    with pytest.raises(InputError, match='row 1: reefing_duration_s = 2 s needs'):
        peak_forces(np.array([[0.1, 3.0, 0.8], [0.0, 2.0, 0.8]]), names=names)


def test_simulate_opening_gives_the_reefed_outputs(venv_bin, tmp_path):
    """The installed executable: --json has both peaks, --csv the stages, --plot is drawn.

    One run of the installed executable (3 to 5 s on the loaded machine: its start-up and
    matplotlib), as test_snatch's.
    """
    import csv
    import json

    table, figure = tmp_path / 'drop.csv', tmp_path / 'drop.png'
    done = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), '--json', '--reefing-drag-area-ratio',
         '0.1', '--reefing-duration-s', '3', '--glide-duration-s', str(GLIDE_S),
         '--csv', str(table), '--plot', str(figure)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    expected = _oracle('validation, 10 % for 3 s')
    for key, (force, time) in (('reefed', PEAKS[:2]), ('disreef', PEAKS[2:])):
        assert summary[force] == pytest.approx(expected[key][0], rel=FORCE_REL)
        assert abs(summary[time] - expected[key][1]) <= TIME_S
    assert summary['peak_stage'] == 'disreef'
    with table.open() as handle:
        stages = [row['stage'] for row in csv.DictReader(handle)]
    assert list(dict.fromkeys(stages)) == [str(int(s)) for s in Stage] or list(
        dict.fromkeys(stages)
    ) == [s.name.lower() for s in Stage]
    assert figure.stat().st_size > 10_000


def test_the_tools_refuse_a_reefing_ratio_without_a_duration(venv_bin):
    """Exit status 2, one line naming the problem, nothing on stdout (as every refusal)."""
    done = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), '--json', '--reefing-drag-area-ratio', '0.1'],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and done.stdout == ''
    assert done.stderr.strip().splitlines() == [
        'simulate_opening: error: reefing_drag_area_ratio = 0.1 needs a reefing_duration_s > 0'
        ' (a reefed stage needs both)'
    ]


def test_the_studies_take_the_reefed_outputs(tmp_path):
    """design_loads --output/--limit and sobol_study --output take the reefed peaks.

    In process, on the smallest designs the tools take (64 drops; 16 Sobol base samples);
    3 to 5 s, most of it loading the batch kernel that asks for more than the peak when no
    earlier test of the session has.
    """
    import json

    from paths import REPO

    from parafoil_sim.loads import design_loads
    from parafoil_sim.study import sobol_study

    config = tmp_path / 'reefed.yaml'
    config.write_text(
        (REPO / 'config' / 'design_loads.yaml')
        .read_text()
        .replace('  canopy_area_m2: 60.0', '  canopy_area_m2: 60.0\n' + ''.join(
            f'  {k}: {v}\n' for k, v in REEFED.items()
        ))
    )  # fmt: skip
    out = tmp_path / 'loads'
    status = design_loads.main(
        ['--config', str(config), '--samples', '64', '--seed', '1', '--out', str(out),
         '--output', 'peak_force_n,reefed_peak_force_n,disreef_peak_time_s',
         '--limit', 'reefed_peak_force_n=3700', '--no-progress']
    )  # fmt: skip
    assert status == 0
    report = json.loads((out / 'loads.json').read_text())
    assert 'reefed_peak_force_n' in json.dumps(report)
    assert 'disreef_peak_time_s' in json.dumps(report)
    sobol = tmp_path / 'sobol.yaml'
    sobol.write_text(
        'inputs:\n  load_mass_kg: {uniform: [180.0, 220.0]}\n'
        '  deploy_speed_mps: {uniform: [35.0, 45.0]}\n'
        'fixed: {reefing_drag_area_ratio: 0.1, reefing_duration_s: 3.0}\n'
        'samples: 16\nseed: 1\nnum_resamples: 10\nconf_level: 0.95\nglide_duration_s: 0.5\n'
    )
    status = sobol_study.main(
        ['--config', str(sobol), '--output', 'reefed_peak_force_n,disreef_peak_force_n',
         '--out', str(tmp_path / 'sobol'), '--no-progress']
    )  # fmt: skip
    assert status == 0
    written = ' '.join(p.read_text() for p in (tmp_path / 'sobol').rglob('*.json'))
    assert 'reefed_peak_force_n' in written and 'disreef_peak_force_n' in written


def test_a_drop_landed_while_reefed_has_no_t_f2_in_the_table_and_plots(tmp_path):
    """The conditions table and its group plot take a drop without a t_f2 (it failed)."""
    from parafoil_sim.offline.plots import plot_drop, plot_group
    from parafoil_sim.offline.simulate_opening import table_row

    result, out = _solver('lands while reefed')
    assert result.summary.t_f2_s is None and out.disreef_peak_force_n is None
    row = table_row(result)
    assert row['t_f2_s'] is None and row['landed']
    other = _solver('validation, 10 % for 3 s')[0]
    plot_group([result, other], 'reefing_drag_area_ratio', tmp_path / 'group.png')
    plot_drop(result, tmp_path / 'drop.png', outputs=out)
    assert (tmp_path / 'group.png').stat().st_size > 10_000
    assert (tmp_path / 'drop.png').stat().st_size > 10_000
