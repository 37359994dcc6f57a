"""The checks of opening_model.md that any correct implementation passes."""

import itertools
import json
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
from paths import TEST_DIR
import pytest

from parafoil_sim.model import batch, compiled, dynamics, kernels, OpeningInputs, simulate_drop
from parafoil_sim.model.atmosphere import density_kgpm3, G0_MPS2
from parafoil_sim.model.batch import peak_forces, STEPS_FILLING, STEPS_INITIAL_INFLATION
from parafoil_sim.model.dynamics import glide_path_angle_rad, Stage
from parafoil_sim.model.stepper import OpeningStepper
from parafoil_sim.offline.conditions import load_conditions, run_conditions


def _closed_form_inputs(n):
    return OpeningInputs(
        deploy_angle_deg=0.0,
        drag_area_initial_ratio=1e-12,  # the bound is > 0; 1e-12 of A is zero to 1e-12
        lambda_initial=40.0,  # a long initial stage so that the peak lies inside it
        inflation_exponent=n,
    )


def _engine_peaks(inputs, engine):
    """(force, time, speed at peak) of the solver, the stepper (1 ms grid) and the batch."""
    s = simulate_drop(inputs, glide_duration_s=0.0, engine=engine).summary
    assert s.peak_stage == Stage.INITIAL_INFLATION
    peaks = {'solver': (s.peak_force_n, s.peak_time_s, s.velocity_at_peak_mps)}
    stepper = OpeningStepper(inputs, engine=engine)
    samples = [stepper.advance_to(k * 1e-3) for k in range(1, int(s.peak_time_s * 2e3))]
    best = max(samples, key=lambda sample: sample.opening_force_n)
    peaks['stepper'] = (best.opening_force_n, best.time_s, best.velocity_mps)
    names = ('inflation_exponent', 'lambda_initial', 'drag_area_initial_ratio')
    x = np.array([[getattr(inputs, name) for name in names]])
    batch = peak_forces(x, names=names, base=inputs, glide_duration_s=0.0, engine=engine)
    peaks['batch'] = (batch.peak_force_n[0], batch.peak_time_s[0], None)
    return peaks


# The compiled variant with g = 0 is built in a child process: numba's cached machine code of
# the default build and a second, uncached build of the same functions in one process can
# resolve each other's symbols.
_WEIGHTLESS_CHILD = """
import json, sys
sys.path[:0] = [{here!r}, {test_dir!r}]
from parafoil_sim.model import batch, compiled
import test_model_checks as checks
weightless = compiled.build({{'G0_MPS2': 0.0}}, cache=False)
batch.STEPS_INITIAL_INFLATION = 10 * batch.STEPS_INITIAL_INFLATION
peaks = checks._engine_peaks(checks._closed_form_inputs({n!r}), weightless)
rows = {{k: [None if x is None else float(x) for x in v] for k, v in peaks.items()}}
print(json.dumps(rows))
"""


@pytest.mark.parametrize('n', [1.0, 2.0])
@pytest.mark.parametrize('mode', ['compiled', 'python'])
def test_closed_form_without_gravity(monkeypatch, mode, n):
    """Check 1: g = 0, (CA)_D,1 = 0, theta_k = 0, peak inside initial inflation.

    Every engine, on the compiled definition built with g = 0 and on the plain Python one.
    The initial stage here lasts 8.7 s, 25 times a Table 4 stage, so the batch's grid gets
    ten times its 80 steps (its accuracy on the Table 4 box is checked against the solver).
    """
    inputs = _closed_form_inputs(n)
    if mode == 'compiled':
        code = _WEIGHTLESS_CHILD.format(
            here=str(Path(__file__).resolve().parent), test_dir=str(TEST_DIR), n=n
        )
        done = subprocess.run(
            [sys.executable, '-c', code], capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr
        peaks = json.loads(done.stdout.strip().splitlines()[-1])
    else:
        monkeypatch.setattr(batch, 'STEPS_INITIAL_INFLATION', 10 * STEPS_INITIAL_INFLATION)
        monkeypatch.setattr(dynamics, 'G0_MPS2', 0.0)
        peaks = _engine_peaks(inputs, compiled.plain_python())
    v_k, m_w = inputs.deploy_speed_mps, inputs.load_mass_kg
    expected = m_w * v_k * n * (n + 2) / (4 * (n + 1))
    assert set(peaks) == {'solver', 'stepper', 'batch'}
    for engine, (force, time, speed) in peaks.items():
        if speed is not None:
            assert speed == pytest.approx(v_k * (n + 2) / (2 * n + 2), rel=1e-3), engine
        assert force * time == pytest.approx(expected, rel=1e-3), engine


def test_closed_form_n1_is_three_eighths(monkeypatch):
    """The spec's figure for n = 1, F_max t_peak = 0.375 m_w v_k, from the solver (no gravity)."""
    monkeypatch.setattr(dynamics, 'G0_MPS2', 0.0)
    inputs = OpeningInputs(
        deploy_angle_deg=0.0, drag_area_initial_ratio=1e-12, lambda_initial=40.0
    )
    s = simulate_drop(inputs, glide_duration_s=0.0, engine=compiled.plain_python()).summary
    product = s.peak_force_n * s.peak_time_s
    assert product / (inputs.load_mass_kg * inputs.deploy_speed_mps) == pytest.approx(0.375, 1e-3)


def _paper_table():
    conditions = load_conditions('config/paper_conditions.yaml')
    results = run_conditions(conditions)
    groups = {}
    for condition, result in zip(conditions, results, strict=True):
        groups.setdefault(condition.group, []).append(result.summary)
    return groups


@pytest.fixture(scope='module')
def table3():
    return _paper_table()


def _increasing(values):
    return all(b > a for a, b in zip(values[:-1], values[1:], strict=True))


def test_table3_force_trends(table3):
    """Check 2: F_max rises with mass, area, speed and angle, falls with altitude."""
    for group in ('load_mass', 'canopy_area', 'deploy_speed', 'deploy_angle'):
        assert _increasing([s.peak_force_n for s in table3[group]]), group
    # Condition 13 (10 m) touches down 0.17 s after line stretch, before any peak: the paper
    # has no ground. Among the conditions that open in the air the force falls with altitude.
    low, *aloft = table3['deploy_altitude']
    assert low.landed and low.final_time_s < low.t_f1_s
    assert _increasing([-s.peak_force_n for s in aloft])


def test_table3_peak_time_trends(table3):
    assert _increasing([s.peak_time_s for s in table3['load_mass']])
    assert _increasing([-s.peak_time_s for s in table3['canopy_area']])
    assert _increasing([-s.peak_time_s for s in table3['deploy_speed']])
    assert _increasing([s.peak_time_s for s in table3['deploy_altitude'][1:]])
    angle_times = [s.peak_time_s for s in table3['deploy_angle']]
    assert max(angle_times) - min(angle_times) < 0.05 * np.mean(angle_times)


def test_table3_peaks_lie_in_initial_inflation(table3):
    for group, rows in table3.items():
        for s in rows:
            if not s.landed:
                assert s.peak_stage == Stage.INITIAL_INFLATION, group
                assert s.peak_time_s < s.t_f1_s


def test_steady_glide_angle():
    """Check 3: the path angle tends to atan((CA)_D,s / (CA)_L,s)."""
    inputs = OpeningInputs(deploy_altitude_m=5000.0)
    s = simulate_drop(inputs, glide_duration_s=120.0).summary
    assert not s.landed
    assert math.radians(s.final_path_angle_deg) == pytest.approx(
        glide_path_angle_rad(inputs), abs=math.radians(0.2)
    )


#: The plain Python definition: the module functions themselves, which a spy on them sees.
PLAIN = compiled.plain_python()


def _recording(monkeypatch):
    """Record (stage, t) of every evaluation of the inflation law of the one definition.

    The engines run on the plain Python definition (:data:`PLAIN`), so the spy sees every
    evaluation.
    """
    calls = []
    original = dynamics.aero_areas_m2

    def spy(stage, t, *args):
        calls.append((stage, t, t))
        return original(stage, t, *args)

    monkeypatch.setattr(dynamics, 'aero_areas_m2', spy)
    return calls


PAPER_STAGES = {Stage.INITIAL_INFLATION, Stage.FILLING, Stage.FULLY_OPEN}


def _assert_no_crossing(calls, inputs, flown=None):
    """Every evaluation of a stage's law lies within the stage (``flown``: a reefed drop's
    constants after disreef, with its t_d and t_f2: the solver's, from which each engine's
    own speed at disreef differs by its integration error, 1e-11 s here)."""
    c = inputs.constants if flown is None else flown
    eps = 1e-12 if flown is None else 1e-9
    assert {c[0] for c in calls} == (PAPER_STAGES if flown is None else set(Stage))
    for stage, t_min, t_max in calls:
        start, end = c.stage_start_s(stage), c.stage_end_s(stage, math.inf)
        assert start - eps <= t_min and t_max <= end + eps, (Stage(stage), t_min, t_max)


def test_solver_never_steps_across_a_kink(monkeypatch):
    inputs = OpeningInputs()
    calls = _recording(monkeypatch)
    simulate_drop(inputs, glide_duration_s=2.0, engine=PLAIN)
    _assert_no_crossing(calls, inputs)


def test_stepper_never_steps_across_a_kink(monkeypatch):
    inputs = OpeningInputs()
    calls = _recording(monkeypatch)
    s = OpeningStepper(inputs, step_s=0.0123, engine=PLAIN)  # 0.0123 divides neither kink
    for k in range(1, 40):
        s.advance_to(0.05 * k)
    _assert_no_crossing(calls, inputs)


#: A reefed drop: its five stages, with the kinks t_f1, t_r1, t_d, t_f2.
REEFED = OpeningInputs(reefing_drag_area_ratio=0.1, reefing_duration_s=0.5)


def _flown(inputs):
    return simulate_drop(inputs, glide_duration_s=0.5).segments[-1].constants


def test_no_engine_steps_across_a_kink_of_a_reefed_drop(monkeypatch):
    flown = _flown(REEFED)
    calls = _recording(monkeypatch)
    simulate_drop(REEFED, glide_duration_s=0.5, engine=PLAIN)
    _assert_no_crossing(calls, REEFED, flown)
    calls.clear()
    s = OpeningStepper(REEFED, step_s=0.0123, engine=PLAIN)
    for k in range(1, 80):
        s.advance_to(0.05 * k)
    _assert_no_crossing(calls, REEFED, flown)
    calls.clear()
    names = ('reefing_drag_area_ratio', 'reefing_duration_s')
    peak_forces(np.array([[0.1, 0.5]]), names=names, glide_duration_s=0.5, engine=PLAIN)
    _assert_no_crossing(calls, REEFED, flown)


def test_batch_never_steps_across_a_kink(monkeypatch):
    calls = _recording(monkeypatch)
    x = np.array([[200.0, 60.0, 40.0, 530.0, 3.0]])
    peak_forces(x, glide_duration_s=1.0, engine=PLAIN)
    _assert_no_crossing(calls, OpeningInputs())
    # The spy sees the RK4 midpoints too: more calls than grid points.
    assert len(calls) > 2 * (STEPS_INITIAL_INFLATION + STEPS_FILLING)


def test_kink_spy_detects_a_crossing(monkeypatch):
    """The no-crossing check itself fails on an integrator that ignores the kinks."""
    inputs = OpeningInputs()
    calls = _recording(monkeypatch)
    monkeypatch.setattr(kernels, 'step_stage', lambda t, c: dynamics.INITIAL_INFLATION)
    s = OpeningStepper(inputs, step_s=0.0123, engine=PLAIN)
    s.advance_to(1.2)
    with pytest.raises(AssertionError):
        _assert_no_crossing(calls + [(Stage.FILLING, 1.2, 1.2), (Stage.FULLY_OPEN, 2, 2)], inputs)


def test_engines_run_the_compiled_definition():
    """The compiled functions are the plain Python definition: equal to rounding."""
    python, fast = compiled.plain_python(), compiled.engine()
    rng = np.random.default_rng(5)
    c = dynamics.DropConstants.from_inputs(OpeningInputs(canopy_area_m2=90.0))
    for _ in range(200):
        stage = int(rng.integers(3))
        args = (stage, rng.uniform(0, 2), *rng.uniform(-50, 80, 2), rng.uniform(0, 2e4), c)
        np.testing.assert_allclose(fast.slopes(*args), python.slopes(*args), rtol=1e-13)
        np.testing.assert_allclose(
            fast.state_force_n(*args), python.state_force_n(*args), rtol=1e-12
        )


def test_paper_sign_would_loop_over():
    """The printed sign of the path-angle equation loops the validation trajectory over."""
    inputs = OpeningInputs()
    c = dynamics.DropConstants.from_inputs(inputs)
    y = np.array([inputs.deploy_speed_mps, inputs.deploy_angle_rad, inputs.deploy_altitude_m])
    t, dt = 0.0, 1e-3
    while t < 4.0:
        stage = c.stage_at(t)
        u, w = y[0] * math.cos(y[1]), y[0] * math.sin(y[1])
        du, dw, dh, _ = dynamics.slopes(stage, t, u, w, y[2], c)
        _, dv, dtheta = dynamics.path_rates(u, w, du, dw)
        # paper: M v dtheta/dt = L - M g cos(theta), i.e. the opposite of ours
        y = y + dt * np.array([dv, -dtheta, dh])
        t += dt
    assert math.degrees(y[1]) < -300.0
    ours = simulate_drop(inputs, glide_duration_s=4.0 - inputs.t_f2_s).path_angle_rad
    assert np.all(np.degrees(ours) > 0.0) and np.all(np.degrees(ours) < 90.0)


def test_component_form_equals_path_form():
    """The one definition (velocity components) against the path form of docs/model.md."""
    rng = np.random.default_rng(3)
    inputs = OpeningInputs(canopy_area_m2=300.0, load_mass_kg=2500.0)
    plain = dynamics.DropConstants.from_inputs(inputs)
    reefed = dynamics.disreef_constants(
        inputs.replace(reefing_drag_area_ratio=0.1, reefing_duration_s=2.0).constants, 30.0
    )
    for _, (c, stages) in zip(range(50), itertools.cycle([(plain, PAPER_STAGES),
                                                          (reefed, set(Stage))])):  # fmt: skip
        v, theta, h = 10 + 60 * rng.random(), rng.uniform(-1.2, 1.5), rng.uniform(0, 15000)
        for stage in stages:
            t = c.stage_start_s(stage) + 0.3
            drag, lift = dynamics.aero_areas_m2(stage, t, c)
            q_over_m = 0.5 * density_kgpm3(h) * v * v / inputs.total_mass_kg
            dv = G0_MPS2 * math.sin(theta) - q_over_m * drag
            dtheta = (G0_MPS2 * math.cos(theta) - q_over_m * lift) / v
            u, w = v * math.cos(theta), v * math.sin(theta)
            du, dw, dh, dx = dynamics.slopes(stage, t, u, w, h, c)
            assert du == pytest.approx(dv * math.cos(theta) - v * math.sin(theta) * dtheta)
            assert dw == pytest.approx(dv * math.sin(theta) + v * math.cos(theta) * dtheta)
            assert (dh, dx) == pytest.approx((-v * math.sin(theta), v * math.cos(theta)))
            speed, accel, rate = dynamics.path_rates(u, w, du, dw)
            assert (speed, accel, rate) == pytest.approx((v, dv, dtheta), rel=1e-9, abs=1e-9)
            force = dynamics.state_force_n(stage, t, u, w, h, c)[1]
            eq2 = inputs.load_mass_kg * math.hypot(
                dv * math.cos(theta), G0_MPS2 - dv * math.sin(theta)
            )
            assert force == pytest.approx(eq2, rel=1e-12)


def test_standard_atmosphere_reference_values():
    # U.S. Standard Atmosphere 1976 tables by geopotential altitude, as the spec's formula
    assert density_kgpm3(0.0) == pytest.approx(1.2250, rel=1e-4)
    assert density_kgpm3(5000.0) == pytest.approx(0.73612, rel=1e-4)
    assert density_kgpm3(11000.0) == pytest.approx(0.36392, rel=1e-4)
    assert density_kgpm3(20000.0) == pytest.approx(0.088035, rel=1e-4)
    h = np.array([0.0, 5000.0, 11000.0, 20000.0])
    np.testing.assert_allclose(density_kgpm3(h), [density_kgpm3(float(x)) for x in h], 1e-14)
