"""The package against an oracle that shares no code with it (test/oracle.py).

Every engine (``simulate_drop``: time series, ``state_at``/``force_at`` and summary figures;
``OpeningStepper``; ``peak_forces``) is compared with the oracle over the whole trajectory,
every stage, for the validation case, the 20 Table 3 conditions and extreme but valid inputs.

Tolerances are not chosen to pass. They are the oracle's own error, estimated by running it
at ``dt`` and ``dt / 2`` (Richardson): for a method of order p >= 1 the difference of the two
runs is at least (2^p - 1) times the error of the finer run, so it bounds that error; plus
the error of the engine under test, estimated the same way where the engine has a step
(the stepper), or its stated contract (the batch: 0.1 % and 1 ms, as the spec asks), and for
the adaptive solver a floor of 1e-7 of each quantity's scale (its rtol is 1e-10; the floor
keeps its round-off and tolerance out of the verdict, and sits far below what a wrong law
moves: see docs/testing.md). A guard checks that the oracle's error estimate is itself small,
so that no comparison passes because the oracle is too coarse to see a difference.
"""

from collections.abc import Mapping
import functools
import math

import numpy as np
import oracle
from paths import REPO
import pytest
import regression_values
import yaml

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.stepper import OpeningStepper

#: The adaptive solver's share of the tolerance, as a fraction of each quantity's scale.
SOLVER_FLOOR = 1e-7
#: The oracle's error estimate must be below this fraction of the scale for a check to count.
ORACLE_GUARD = 1e-4
#: The batch's contract (spec: peak force to 0.1 %, peak time to 1 ms).
BATCH_REL, BATCH_TIME_S = 1e-3, 1e-3


def _table3():
    rows = yaml.safe_load((REPO / 'config' / 'paper_conditions.yaml').read_text())['conditions']
    return [
        (f'table3-{row["id"]}', {k: float(v) for k, v in row.items() if k not in ('id', 'group')})
        for row in rows
    ]


#: (id, input overrides, oracle step dt in s). The step only sets the oracle's accuracy,
#: which the guard checks; a stiffer case (light, fast, n = 0.25) gets a shorter one.
CASES = [
    ('validation', {}, 1e-3),
    *[(name, values, 2e-3) for name, values in _table3()],
    # the corners of the input box: heaviest load at the highest wing loading (50 kg/m^2),
    # light loads at the lowest (1 kg/m^2 since issue 26; 2 before), Yakimenko's small system
    # (2.2 kg under 1.5 m^2), the smallest and the largest canopy
    ('heavy-20000kg', {'load_mass_kg': 20000.0, 'canopy_area_m2': 400.0}, 1e-3),
    ('light-20kg', {'load_mass_kg': 20.0, 'canopy_area_m2': 10.0}, 5e-4),
    ('lightest-10kg-1kgpm2', {'load_mass_kg': 10.0, 'canopy_area_m2': 10.0}, 5e-4),
    ('yakimenko-2.2kg', {'load_mass_kg': 2.2, 'canopy_area_m2': 1.5}, 5e-4),
    ('parafoil-2000kg', {'parafoil_mass_kg': 2000.0}, 1e-3),
    ('small-area-0.5m2', {'canopy_area_m2': 0.5, 'load_mass_kg': 10.0}, 1e-3),
    ('large-area-2000m2', {'canopy_area_m2': 2000.0, 'load_mass_kg': 4000.0}, 5e-4),
    ('fast-300mps', {'deploy_speed_mps': 300.0}, 2.5e-4),
    ('stratosphere-19km', {'deploy_altitude_m': 19000.0, 'deploy_speed_mps': 150.0}, 1e-3),
    (
        'across-tropopause',
        {'deploy_altitude_m': 11400.0, 'deploy_speed_mps': 150.0, 'deploy_angle_deg': 60.0},
        1e-3,
    ),
    ('climb-60deg', {'deploy_angle_deg': -60.0, 'deploy_speed_mps': 100.0}, 1e-3),
    ('straight-down', {'deploy_angle_deg': 90.0}, 1e-3),
    ('from-ground-climbing', {'deploy_altitude_m': 0.0, 'deploy_angle_deg': -30.0}, 1e-3),
    ('n-0.25', {'inflation_exponent': 0.25}, 5e-4),
    ('n-8', {'inflation_exponent': 8.0}, 1e-3),
    ('n-3-short', {'inflation_exponent': 3.0, 'lambda_initial': 2.5}, 1e-3),
]
CASE_IDS = [c[0] for c in CASES]
BY_ID = {c[0]: c for c in CASES}
#: The stepper (pure Python, slow) runs on a subset that still holds every kind of case.
STEPPER_IDS = [i for i in CASE_IDS if not i.startswith('table3-')] + ['table3-1', 'table3-13']


def summary_value(result, key):
    """A summary figure, whether the summary is a dict or a dataclass with these names."""
    s = result.summary
    return s[key] if isinstance(s, Mapping) else getattr(s, key)


@functools.cache
def oracle_pair(case_id):
    _, values, dt = BY_ID[case_id]
    return oracle.simulate_pair(values, dt)


@functools.cache
def package_drop(case_id):
    return simulate_drop(OpeningInputs(**BY_ID[case_id][1]))


def oracle_at(trajectory, times):
    """Columns (v, theta, h, x, F) of the oracle at ``times``."""
    rows = []
    for t in times:
        y, force = trajectory.at(float(t))
        rows.append((*y, force))
    return np.array(rows).T


def solver_series(result, n):
    """Columns (v, theta, h, x, F) of the first ``n`` rows of the solver's time series."""
    columns = ('velocity_mps', 'path_angle_rad', 'altitude_m', 'downrange_m', 'opening_force_n')
    return np.array([getattr(result, name)[:n] for name in columns])


def scales(fine):
    """The scale of each quantity (v, theta, h, x, F) that the floor and the guard refer to."""
    v_max = max(y[0] for y in fine.y)
    length = v_max * fine.t[-1]  # no drop flies further than its top speed times its time
    return np.array([v_max, 1.0, length, length, max(fine.force)])


QUANTITIES = ('speed', 'path angle', 'altitude', 'downrange', 'opening force')


def on_branch(angle_rad, reference_rad):
    """``angle_rad`` moved by whole turns to the branch of ``reference_rad``.

    A path angle is defined modulo a full turn: the package reports it in (-pi, pi] (the
    angle of the velocity components), the oracle integrates theta itself, which keeps
    counting when a fast drop loops over.
    """
    return angle_rad + 2.0 * np.pi * np.round((reference_rad - angle_rad) / (2.0 * np.pi))


def deviation(columns, reference):
    """max |engine - oracle| per quantity (v, theta, h, x, F), theta modulo a full turn."""
    columns = np.array(columns, dtype=float)
    columns[1] = on_branch(columns[1], reference[1])
    return np.max(np.abs(columns - reference), axis=1)


def assert_within(name, deviation, oracle_error, scale, engine_error):
    """max |engine - oracle| <= the oracle's error estimate + the engine's, per quantity."""
    for k, q in enumerate(QUANTITIES):
        assert oracle_error[k] <= ORACLE_GUARD * scale[k], f'{name}: oracle too coarse for {q}'
        tolerance = oracle_error[k] + engine_error[k]
        assert deviation[k] <= tolerance, (
            f'{name}: {q} differs from the oracle by {deviation[k]:.3e}, '
            f'more than its error bound {tolerance:.3e}'
        )


@pytest.mark.parametrize('case_id', CASE_IDS)
def test_solver_trajectory_matches_oracle(case_id):
    """Time series and dense output of simulate_drop, at every output time, every stage."""
    coarse, fine = oracle_pair(case_id)
    result = package_drop(case_id)
    times = result.time_s
    assert times[-1] == pytest.approx(fine.t[-1], abs=1e-6)
    times = times[times <= min(fine.t[-1], coarse.t[-1])]
    ref, ref_coarse = oracle_at(fine, times), oracle_at(coarse, times)
    n = len(times)
    series = solver_series(result, n)
    dense = np.array([[*result.state_at(t), result.force_at(t)] for t in times[::7]]).T
    estimate = np.max(np.abs(ref_coarse - ref), axis=1)
    scale = scales(fine)
    floor = SOLVER_FLOOR * scale
    assert_within(case_id, deviation(series, ref), estimate, scale, floor)
    assert_within(f'{case_id} state_at', deviation(dense, ref[:, ::7]), estimate, scale, floor)
    # every stage the window reaches is in the comparison
    stages_reached = {s for s, t in zip(fine.stage, fine.t, strict=True) if t < fine.t[-1]}
    assert set(np.unique(result.stage[:n])) == stages_reached


@pytest.mark.parametrize('case_id', CASE_IDS)
def test_solver_summary_matches_oracle(case_id):
    coarse, fine = oracle_pair(case_id)
    result = package_drop(case_id)
    s = functools.partial(summary_value, result)
    d = fine.drop
    scale = scales(fine)
    floor = SOLVER_FLOOR * scale
    assert s('t_f1_s') == pytest.approx(d.t_f1, rel=1e-12)
    assert s('t_f2_s') == pytest.approx(d.t_f2, rel=1e-12)
    # the peak: force, time and the speed there
    (f_c, t_c, v_c), (f_f, t_f, v_f) = coarse.peak(), fine.peak()
    assert abs(s('peak_force_n') - f_f) <= abs(f_c - f_f) + floor[4]
    assert abs(s('velocity_at_peak_mps') - v_f) <= abs(v_c - v_f) + floor[0]
    assert abs(s('peak_time_s') - t_f) <= abs(t_c - t_f) + 1e-6  # 0.1 % of the spec's 1 ms
    assert s('peak_load_factor') == pytest.approx(s('peak_force_n') / (d.m_w * oracle.G), 1e-12)
    # full opening: the state at t_f2 (a grid point of both oracle runs)
    if fine.t[-1] > d.t_f2:
        y_c, y_f = coarse.at(d.t_f2)[0], fine.at(d.t_f2)[0]
        angle_tol = math.degrees(abs(y_c[1] - y_f[1]) + floor[1])
        got = math.radians(s('path_angle_full_open_deg'))
        assert math.degrees(on_branch(got, y_f[1])) == pytest.approx(
            math.degrees(y_f[1]), abs=angle_tol
        )
        loss_tol = abs(y_c[2] - y_f[2]) + floor[2]
        loss = d.y0[2] - y_f[2]
        assert s('altitude_loss_opening_m') == pytest.approx(loss, abs=loss_tol)
    else:
        assert s('path_angle_full_open_deg') is None and s('altitude_loss_opening_m') is None
    # the end of the window: glide end or touchdown
    end_c, end_f = coarse.y[-1], fine.y[-1]
    assert bool(s('landed')) == fine.landed
    assert s('final_time_s') == pytest.approx(
        fine.t[-1], abs=abs(coarse.t[-1] - fine.t[-1]) + 1e-6
    )
    assert s('final_speed_mps') == pytest.approx(end_f[0], abs=abs(end_c[0] - end_f[0]) + floor[0])
    final_angle_tol = math.degrees(abs(end_c[1] - end_f[1]) + floor[1])
    final = on_branch(math.radians(s('final_path_angle_deg')), end_f[1])
    assert math.degrees(final) == pytest.approx(math.degrees(end_f[1]), abs=final_angle_tol)
    assert s('final_altitude_m') == pytest.approx(
        max(end_f[2], 0.0), abs=abs(end_c[2] - end_f[2]) + floor[2]
    )


def _stepper_columns(step_s, inputs, times):
    stepper = OpeningStepper(inputs, step_s=step_s)
    rows = []
    for t in times:
        p = stepper.advance_to(float(t))
        rows.append(
            (p.velocity_mps, p.path_angle_rad, p.altitude_m, p.downrange_m, p.opening_force_n)
        )
    return np.array(rows).T


@pytest.mark.parametrize('case_id', STEPPER_IDS)
def test_stepper_matches_oracle(case_id):
    """OpeningStepper at its default step; its own error from the same run at half the step.

    In flight, the default-step run's error is 2^p / (2^p - 1) <= 2 times its difference
    from the half-step run (order p >= 1), hence the factor 2. Touchdown is placed by linear
    interpolation of h over the last step, which is not a smooth function of the step, so
    there the bound is the interpolation error instead: |dt| <= step^2 max|h''| / (8 |h'|).
    """
    coarse, fine = oracle_pair(case_id)
    inputs = OpeningInputs(**BY_ID[case_id][1])
    d = fine.drop
    step = 1e-3
    # every stage and 2 s of the glide; a drop that lands, up to its last step in the air
    t_land = fine.t[-1] if fine.landed else math.inf
    end = t_land - step if fine.landed else d.t_f2 + 2.0
    times = np.unique(np.concatenate([np.linspace(0.0, end, 400)[1:], [d.t_f1, d.t_f2]]))
    times = times[times <= end]
    ref, ref_coarse = oracle_at(fine, times), oracle_at(coarse, times)
    full, half = _stepper_columns(step, inputs, times), _stepper_columns(step / 2, inputs, times)
    estimate = np.max(np.abs(ref_coarse - ref), axis=1)
    own_error = 2.0 * np.max(np.abs(full - half), axis=1)
    assert_within(case_id, deviation(full, ref), estimate, scales(fine), own_error)
    if not fine.landed:
        return
    landed = OpeningStepper(inputs, step_s=step).advance_to(t_land + 0.5)
    assert landed.landed and landed.altitude_m == 0.0
    stage = fine.stage[-1]
    ends = [fine.at(t) for t in (t_land - step, t_land)]
    rates = [d.rates(stage, t, y) for t, (y, _) in zip((t_land - step, t_land), ends, strict=True)]
    h_dd = max(
        abs(dv * math.sin(y[1]) + y[0] * math.cos(y[1]) * dtheta)
        for (y, _), (dv, dtheta, _, _) in zip(ends, rates, strict=True)
    )
    late = step**2 * h_dd / (8 * abs(rates[1][2])) + abs(coarse.t[-1] - t_land)
    assert landed.time_s == pytest.approx(t_land, abs=late)
    force_rate = (ends[1][1] - fine.at(t_land - 1e-4)[1]) / 1e-4
    y_land = (*fine.y[-1], fine.force[-1])
    got = (landed.velocity_mps, landed.path_angle_rad, 0.0, landed.downrange_m)
    got = (*got, landed.opening_force_n)
    for k, rate in enumerate((*rates[1][:2], 0.0, rates[1][3], force_rate)):
        tolerance = estimate[k] + own_error[k] + abs(rate) * late
        assert abs(got[k] - y_land[k]) <= tolerance, f'{QUANTITIES[k]} at touchdown'


@pytest.mark.parametrize('case_id', ['validation', 'n-3-short'])
def test_stepper_and_oracle_converge_at_fourth_order(case_id):
    """Halving the step cuts the error 16-fold (RK4) in both fixed-step integrators.

    This is what makes the Richardson bounds above sound (order p >= 1 is all they assume),
    and it catches a stepper that is convergent but of lower order, which those bounds would
    let through. Measured as log2 of the ratio of successive differences at steps 20, 10 and
    5 ms, on output times that are multiples of 20 ms.
    """
    values = BY_ID[case_id][1]
    inputs = OpeningInputs(**values)
    times = 0.02 * np.arange(1, int((inputs.t_f2_s + 1.0) / 0.02))
    stepper = [_stepper_columns(h, inputs, times) for h in (0.02, 0.01, 0.005)]
    oracles = [oracle_at(oracle.simulate(values, 0.02, 1.0, refine=r), times) for r in (1, 2, 4)]
    for name, (a, b, c) in (('stepper', stepper), ('oracle', oracles)):
        d1 = np.max(np.abs(a - b), axis=1)
        d2 = np.max(np.abs(b - c), axis=1)
        order = np.log2(d1 / d2)
        assert np.all((3.5 < order) & (order < 4.5)), f'{name}: observed orders {order}'


@functools.cache
def batch_peaks():
    """peak_forces on every case in one call, every model input a column."""
    names = tuple(oracle.DEFAULTS)
    x = np.array([[{**oracle.DEFAULTS, **values}[k] for k in names] for _, values, _ in CASES])
    return peak_forces(x, names=names)


#: Known defects the oracle found: the batch's 80 fixed steps over initial inflation miss the
#: spec's 0.1 % / 1 ms when the peak comes early in a long or singular first stage. Strict, so
#: that the fix turns these into failures to be removed from here.
BATCH_KNOWN_MISSES: dict[str, str] = {}


@pytest.mark.parametrize(
    'case_id',
    [
        pytest.param(i, marks=pytest.mark.xfail(strict=True, reason=BATCH_KNOWN_MISSES[i]))
        if i in BATCH_KNOWN_MISSES
        else i
        for i in CASE_IDS
    ],
)
def test_batch_matches_oracle(case_id):
    """peak_forces to its contract (0.1 %, 1 ms) plus the oracle's own error."""
    k = CASE_IDS.index(case_id)
    batch = batch_peaks()
    coarse, fine = oracle_pair(case_id)
    (f_c, t_c, _), (f_f, t_f, _) = coarse.peak(), fine.peak()
    assert abs(batch.peak_force_n[k] - f_f) <= BATCH_REL * f_f + abs(f_c - f_f)
    assert abs(batch.peak_time_s[k] - t_f) <= BATCH_TIME_S + abs(t_c - t_f)


def test_recorded_values_are_unchanged_and_agree_with_the_oracle():
    """regression_values.py: the model's own outputs, checked for change and against the oracle.

    "Unchanged" means to 1e-7, the solver's floor above: a change below it is not a change of
    the model. The recorded peaks must also agree with the oracle, so the regression file
    never carries a number that nothing independent supports.
    """
    result = package_drop('validation')
    for key, recorded in regression_values.VALIDATION_SUMMARY.items():
        now = summary_value(result, key)
        if isinstance(recorded, float):
            assert now == pytest.approx(recorded, rel=SOLVER_FLOOR), key
        else:
            assert str(getattr(now, 'name', now)).lower() == str(recorded).lower(), key
    recorded = regression_values.VALIDATION_SUMMARY
    printed = regression_values.VALIDATION_PRINTED
    assert f'{recorded["peak_force_n"]:.1f}' == printed['peak_force_n']
    assert f'{recorded["peak_time_s"]:.3f}' == printed['peak_time_s']
    d = oracle.Drop({})
    assert regression_values.DEPLOYED_MESSAGE == (
        f'deployed: peak opening force {printed["peak_force_n"]} N at {printed["peak_time_s"]} s;'
        f' t_f1 {d.t_f1:.3f} s; t_f2 {d.t_f2:.3f} s'
    )
    peaks = {'validation': (recorded['peak_force_n'], recorded['peak_time_s'])}
    peaks.update({f'table3-{k}': v for k, v in regression_values.TABLE3_PEAKS.items()})
    for case_id, (force, time) in peaks.items():
        now = package_drop(case_id)
        assert summary_value(now, 'peak_force_n') == pytest.approx(force, rel=SOLVER_FLOOR)
        assert summary_value(now, 'peak_time_s') == pytest.approx(time, rel=SOLVER_FLOOR)
        coarse, fine = oracle_pair(case_id)
        (f_c, t_c, _), (f_f, t_f, _) = coarse.peak(), fine.peak()
        assert abs(force - f_f) <= abs(f_c - f_f) + SOLVER_FLOOR * f_f, case_id
        assert abs(time - t_f) <= abs(t_c - t_f) + 1e-6, case_id


def agreement_table():
    """Rows (case, engine, max |deviation| / scale per quantity, same for the oracle's error)."""
    rows = []
    for case_id in CASE_IDS:
        coarse, fine = oracle_pair(case_id)
        result = package_drop(case_id)
        times = result.time_s[result.time_s <= min(fine.t[-1], coarse.t[-1])]
        ref, ref_coarse = oracle_at(fine, times), oracle_at(coarse, times)
        n = len(times)
        series = solver_series(result, n)
        scale = scales(fine)
        oracle_error = np.max(np.abs(ref_coarse - ref), axis=1) / scale
        rows.append((case_id, np.max(np.abs(series - ref), axis=1) / scale, oracle_error))
    return rows


if __name__ == '__main__':
    # python test/model/test_oracle.py: the figures quoted in docs/testing.md
    print('solver time series vs oracle, max |deviation| / scale (oracle error estimate)')
    print(f'{"case":24s}' + ''.join(f'{q:>22s}' for q in QUANTITIES))
    worst = np.zeros(5)
    worst_oracle = np.zeros(5)
    for case_id, deviation, oracle_error in agreement_table():
        worst = np.maximum(worst, deviation)
        worst_oracle = np.maximum(worst_oracle, oracle_error)
        cells = ''.join(
            f'{a:11.1e} ({b:7.1e})' for a, b in zip(deviation, oracle_error, strict=True)
        )
        print(f'{case_id:24s}{cells}')
    cells = ''.join(f'{a:11.1e} ({b:7.1e})' for a, b in zip(worst, worst_oracle, strict=True))
    print(f'{"worst":24s}{cells}')
    batch = batch_peaks()
    print('\npeaks vs oracle: solver and batch, relative force and time (ms) differences')
    for k, case_id in enumerate(CASE_IDS):
        coarse, fine = oracle_pair(case_id)
        f_f, t_f, _ = fine.peak()
        result = package_drop(case_id)
        solver_force = summary_value(result, 'peak_force_n') / f_f - 1
        solver_time = (summary_value(result, 'peak_time_s') - t_f) * 1e3
        batch_force = batch.peak_force_n[k] / f_f - 1
        batch_time = (batch.peak_time_s[k] - t_f) * 1e3
        print(
            f'{case_id:24s} solver {solver_force:+9.1e} {solver_time:+9.1e} ms'
            f'   batch {batch_force:+9.1e} {batch_time:+8.3f} ms'
        )
