"""The snatch at line stretch (opening_stages.md): closed forms, the oracle, the trajectory.

The lines come taut between the load and a slower canopy pack; the tension T of the line
spring-damper adds to the opening force at the load for a few milliseconds and leaves the
trajectory unchanged. Checked against independent values: the undamped closed form
(``dv sqrt(k mu)`` at ``(pi/2) sqrt(mu/k)``, slack at ``pi sqrt(mu/k)``), the oracle of
test/oracle.py (its own RK4 of ``mu x'' = -max(0, k x + c x')``, no closed form, sharing no
code), and the identity that the snatch is internal to the system (momentum: the trajectory
and the opening force are the same to the bit with and without one). Tolerances: the spec's
0.1 % for forces and 0.01 ms for the snatch's times offline (the node's reply: 1 ms, the
issue's), and the closed form to 1e-12.
"""

import functools
import math

import numpy as np
import oracle
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import drop_outputs, peak_forces
from parafoil_sim.model.parameters import InputError
from parafoil_sim.model.solver_outputs import solver_outputs
from parafoil_sim.model.stepper import OpeningStepper

SNATCH_NAMES = ('snatch_speed_mps', 'line_stiffness_n_per_m', 'line_damping_ratio')
LINE = ('peak_line_force_n', 'snatch_force_n', 'snatch_time_s', 'snatch_duration_s')

#: Snatches over the input box: light and heavy packs, soft and stiff lines, undamped to
#: heavily damped (where T peaks at t = 0), and one whose line force peaks at the opening's
#: peak rather than in the snatch.
CASES = {
    'issue (10 kg, 8 m/s)': {'parafoil_mass_kg': 10.0, 'snatch_speed_mps': 8.0},
    'undamped': {'parafoil_mass_kg': 10.0, 'snatch_speed_mps': 8.0, 'line_damping_ratio': 0.0},
    'heavy damping': {
        'parafoil_mass_kg': 40.0,
        'snatch_speed_mps': 5.0,
        'line_damping_ratio': 0.8,
    },
    'soft lines, fast deploy': {
        'parafoil_mass_kg': 20.0,
        'snatch_speed_mps': 20.0,
        'line_stiffness_n_per_m': 1e4,
        'deploy_speed_mps': 80.0,
    },
    'stiff, light pack': {
        'parafoil_mass_kg': 1.0,
        'snatch_speed_mps': 3.0,
        'line_stiffness_n_per_m': 1e8,
        'line_damping_ratio': 0.3,
    },
    'small snatch under a big opening': {
        'parafoil_mass_kg': 2.0,
        'snatch_speed_mps': 0.5,
        'line_stiffness_n_per_m': 1e5,
    },
}


def _inputs(values):
    return OpeningInputs(**values)


@functools.cache
def _oracle(name):
    return oracle.snatch(CASES[name])


@functools.cache
def _solver(name):
    return solver_outputs(simulate_drop(_inputs(CASES[name])))


@functools.cache
def _batch():
    names = tuple(sorted({k for values in CASES.values() for k in values}))
    base = OpeningInputs()
    x = np.array([[values.get(k, getattr(base, k)) for k in names] for values in CASES.values()])
    return drop_outputs(x, names=names)


#: The spec resolves the snatch offline to 0.1 % and 0.01 ms (opening_stages.md).
SNATCH_REL, SNATCH_TIME_S = 1e-3, 1e-5


def _check(name, force, time, duration, line):
    t_max, t_peak, t_s, f_line, _ = _oracle(name)
    assert force == pytest.approx(t_max, rel=SNATCH_REL), name
    assert abs(time - t_peak) <= SNATCH_TIME_S, name
    assert abs(duration - t_s) <= SNATCH_TIME_S, name
    assert line == pytest.approx(f_line, rel=SNATCH_REL), name


@pytest.mark.parametrize('name', CASES)
def test_solver_agrees_with_the_oracle(name):
    out = _solver(name)
    _check(name, out.snatch_force_n, out.snatch_time_s, out.snatch_duration_s,
           out.peak_line_force_n)  # fmt: skip


@pytest.mark.parametrize('k,name', list(enumerate(CASES)))
def test_batch_agrees_with_the_oracle(k, name):
    batch = _batch()
    _check(name, *(float(batch.column(output)[k]) for output in LINE[1:]),
           float(batch.column('peak_line_force_n')[k]))  # fmt: skip


@pytest.mark.parametrize('name', CASES)
def test_stepper_agrees_with_the_oracle(name):
    """The stepper's F_k + T sampled every 0.01 ms over the snatch (the node's riser force)."""
    inputs = _inputs(CASES[name])
    t_s = _oracle(name)[2]
    stepper = OpeningStepper(inputs, step_s=1e-5)
    best = 0.0
    for t in np.linspace(0.0, t_s, int(math.ceil(t_s / 1e-5)) + 1):
        force = stepper.advance_to(float(t)).opening_force_n
        best = max(best, force + stepper.snatch_tension_n())
    best = max(best, _solver(name).peak_force_n)  # after the snatch: the opening's peak
    assert best == pytest.approx(_oracle(name)[3], rel=1e-3), name


def test_the_oracle_resolves_its_own_snatch():
    """The oracle at half its steps moves its figures far less than the tolerances."""
    values = CASES['issue (10 kg, 8 m/s)']
    fine, coarse = oracle.snatch(values), oracle.snatch(values, steps=10000)
    assert abs(fine[0] - coarse[0]) < 1e-3 * SNATCH_REL * fine[0]
    assert abs(fine[1] - coarse[1]) < 1e-1 * SNATCH_TIME_S
    assert abs(fine[2] - coarse[2]) < 1e-3 * SNATCH_TIME_S
    assert abs(fine[3] - coarse[3]) < 1e-3 * SNATCH_REL * fine[3]


def test_undamped_snatch_is_the_closed_form():
    """zeta = 0: T_max = dv sqrt(k mu) at (pi/2) sqrt(mu/k), slack at pi sqrt(mu/k)."""
    m_w, m_s, dv, k = 200.0, 10.0, 8.0, 1e6
    mu = m_w * m_s / (m_w + m_s)
    out = _solver('undamped')
    assert out.snatch_force_n == pytest.approx(dv * math.sqrt(k * mu), rel=1e-12)
    assert out.snatch_time_s == pytest.approx(0.5 * math.pi * math.sqrt(mu / k), rel=1e-12)
    assert out.snatch_duration_s == pytest.approx(math.pi * math.sqrt(mu / k), rel=1e-12)
    # the figure: with a 10 kg canopy at 8 m/s the line load is about 3 x the opening's
    assert 2.5 < out.peak_line_force_n / out.peak_force_n < 3.5


def test_the_snatch_leaves_the_trajectory_unchanged():
    """Internal to the system (momentum): the state and F_k are those without a snatch."""
    values = CASES['issue (10 kg, 8 m/s)']
    without = {k: v for k, v in values.items() if k not in SNATCH_NAMES}
    a, b = simulate_drop(_inputs(values)), simulate_drop(_inputs(without))
    for column in ('time_s', 'velocity_mps', 'path_angle_rad', 'altitude_m', 'opening_force_n'):
        assert np.array_equal(getattr(a, column), getattr(b, column)), column
    assert a.summary == b.summary or a.summary.as_dict() == b.summary.as_dict()
    names = tuple(values)
    x = np.array([[values[k] for k in names], [without.get(k, 0.0) for k in names]])
    peaks = peak_forces(x, names=names)
    assert peaks.peak_force_n[0] == peaks.peak_force_n[1]
    assert peaks.peak_time_s[0] == peaks.peak_time_s[1]
    one, two = OpeningStepper(_inputs(values)), OpeningStepper(_inputs(without))
    assert one.advance_to(1.0) == two.advance_to(1.0)


def test_without_a_snatch_the_line_force_is_the_peak_force():
    out = solver_outputs(simulate_drop(OpeningInputs()))
    assert out.peak_line_force_n == out.peak_force_n
    assert (out.snatch_force_n, out.snatch_time_s, out.snatch_duration_s) == (None, None, None)
    x = np.array([[200.0, 40.0], [150.0, 60.0]])
    many = drop_outputs(x, names=('load_mass_kg', 'deploy_speed_mps'))
    assert np.array_equal(many.column('peak_line_force_n'), many.column('peak_force_n'))
    for name in LINE[1:]:
        assert many.undefined(name).all()


def test_a_snatch_needs_a_canopy_mass():
    with pytest.raises(InputError, match='snatch_speed_mps = 5 m/s needs a canopy mass'):
        OpeningInputs(snatch_speed_mps=5.0)
    x = np.array([[5.0, 10.0], [5.0, 0.0]])
    with pytest.raises(InputError, match='row 1: snatch_speed_mps'):
        peak_forces(x, names=('snatch_speed_mps', 'parafoil_mass_kg'))
    with pytest.raises(InputError, match='line_damping_ratio = 1 is outside'):
        OpeningInputs(line_damping_ratio=1.0)


def test_the_riser_force_carries_the_snatch():
    """The telemetry's riser force: m_w |f| plus T along the risers, the rest unchanged."""
    from parafoil_sim.sensors.telemetry import Telemetry

    values = CASES['issue (10 kg, 8 m/s)']
    without = {k: v for k, v in values.items() if k not in SNATCH_NAMES}
    snatch = oracle.Snatch(values)
    solution = snatch.solve(1e-7)
    for t in (0.0, 0.002, 0.004, 0.02):
        a = Telemetry(_inputs(values)).sample(OpeningStepper(_inputs(values)).advance_to(t))
        b = Telemetry(_inputs(without)).sample(OpeningStepper(_inputs(without)).advance_to(t))
        assert a.riser_force_n - b.riser_force_n == pytest.approx(
            snatch.at(solution, t), rel=1e-6, abs=1e-6
        ), t
        cross = a.riser_force_x_n * b.riser_force_z_n - a.riser_force_z_n * b.riser_force_x_n
        assert abs(cross) <= 1e-12 * a.riser_force_n * b.riser_force_n  # along the risers
        assert a.specific_force_x_mps2 == b.specific_force_x_mps2
    late = Telemetry(_inputs(values)).sample(OpeningStepper(_inputs(values)).advance_to(0.5))
    early = Telemetry(_inputs(without)).sample(OpeningStepper(_inputs(without)).advance_to(0.5))
    assert late == early or late.riser_force_x_n == early.riser_force_x_n


def test_the_deploy_reply_and_diagnostics_give_the_snatch():
    from parafoil_sim.node.drop_session import DropSession, predict
    from parafoil_sim.node.drop_settings import DropSettings
    from parafoil_sim.node.health import drop_status

    plain = predict(DropSettings())
    assert plain.snatch_force_n is None and 'snatch' not in plain.reply()
    assert 'snatch' not in dict(drop_status(None, 0.0, 0, prediction=plain).values)
    settings = DropSettings.from_values(CASES['issue (10 kg, 8 m/s)'])
    prediction = predict(settings)
    t_max, t_peak, _, f_line, _ = _oracle('issue (10 kg, 8 m/s)')
    assert prediction.snatch_force_n == pytest.approx(t_max, rel=1e-3)
    assert prediction.peak_line_force_n == pytest.approx(f_line, rel=1e-3)
    assert prediction.reply().endswith(
        f'; snatch {prediction.snatch_force_n:.1f} N at {1000.0 * prediction.snatch_time_s:.2f}'
        f' ms; peak line force {prediction.peak_line_force_n:.1f} N'
    )
    session = DropSession(settings, 0.0, 0)
    values = dict(drop_status(session, 0.0, 0, prediction=prediction).values)
    assert float(values['snatch_force_n']) == pytest.approx(t_max, rel=1e-3)
    assert abs(float(values['snatch_time_s']) - t_peak) <= 1e-3
    assert float(values['peak_line_force_n']) == pytest.approx(f_line, rel=1e-3)


def test_simulate_opening_writes_the_line_force(venv_bin, tmp_path):
    """The installed executable: --csv has F_k + T, --plot draws the snatch, --json its outputs."""
    import csv
    import json
    import os
    import subprocess

    values = CASES['issue (10 kg, 8 m/s)']
    table, figure = tmp_path / 'drop.csv', tmp_path / 'drop.png'
    done = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), '--json', '--parafoil-mass-kg', '10',
         '--snatch-speed-mps', '8', '--csv', str(table), '--plot', str(figure)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    t_max, _, t_s, f_line, _ = _oracle('issue (10 kg, 8 m/s)')
    assert summary['snatch_force_n'] == pytest.approx(t_max, rel=1e-3)
    assert summary['peak_line_force_n'] == pytest.approx(f_line, rel=1e-3)
    snatch = oracle.Snatch(values)
    solution = snatch.solve(1e-7)
    with table.open() as handle:
        rows = list(csv.DictReader(handle))
    inside = 0
    for row in rows:
        t = float(row['time_s'])
        extra = float(row['line_force_n']) - float(row['opening_force_n'])
        assert extra == pytest.approx(snatch.at(solution, t), rel=1e-6, abs=1e-6), t
        inside += 0.0 < t < t_s
    assert inside >= 1 and figure.stat().st_size > 10_000
    refused = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), '--snatch-speed-mps', '8'],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert refused.returncode == 2 and refused.stdout == ''
    assert 'snatch_speed_mps = 8 m/s needs a canopy mass' in refused.stderr
