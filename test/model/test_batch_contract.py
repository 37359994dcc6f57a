"""The batch's contract (peak force to 0.1 %, peak time to 1 ms) over the whole input box.

test_batch_accuracy.py holds the batch to it on the paper's Table 4 box; here the drops range
over every bounded model input (INPUT_SPECS: masses, area, speed, altitude, angle and the
exponent n, spread log-uniformly where the range spans decades), so that a step rule fitted
to the Table 4 stages (t_f1 about 1 to 2 s, n = 1) would fail. The reference is the adaptive
solver (rtol 1e-10), whose own error is far below the contract; the oracle tests check the
solver against code that shares nothing with the package.
"""

import math

import numpy as np
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.parameters import InputError, SPECS_BY_NAME

#: The spec's contract for the batch.
FORCE_REL, TIME_S = 1e-3, 1e-3
#: Inputs drawn log-uniformly between their bounds (ranges of decades).
LOG_UNIFORM = ('load_mass_kg', 'canopy_area_m2', 'deploy_speed_mps')
UNIFORM = ('deploy_altitude_m', 'deploy_angle_deg')


def box_samples(n, seed):
    """``n`` points of the input box: drawn over each input's bounds, kept where the inputs
    together are valid (the wing loading bound), so the rows spread over the whole box."""
    rng = np.random.default_rng(seed)
    names = [*LOG_UNIFORM, *UNIFORM, 'inflation_exponent', 'parafoil_mass_kg']
    rows = []
    while len(rows) < n:
        row = {}
        for name in LOG_UNIFORM:
            spec = SPECS_BY_NAME[name]
            row[name] = math.exp(rng.uniform(math.log(spec.lower), math.log(spec.upper)))
        for name in UNIFORM:
            spec = SPECS_BY_NAME[name]
            row[name] = rng.uniform(spec.lower, spec.upper)
        n_spec = SPECS_BY_NAME['inflation_exponent']
        row['inflation_exponent'] = math.exp(
            rng.uniform(math.log(n_spec.lower), math.log(n_spec.upper))
        )
        row['parafoil_mass_kg'] = rng.uniform(0.0, 1.0) * min(
            row['load_mass_kg'], SPECS_BY_NAME['parafoil_mass_kg'].upper
        )
        try:
            OpeningInputs(**row)
        except InputError:
            continue  # outside the box taken as a whole (wing loading): draw again
        rows.append([row[name] for name in names])
    return names, np.array(rows)


def test_batch_meets_its_contract_over_the_input_box():
    names, x = box_samples(60, seed=13)
    # the extremes the oracle found: a long initial inflation, and n at its lower bound
    extra = np.array(
        [
            [4000.0, 2000.0, 40.0, 530.0, 3.0, 1.0, 0.0],
            [200.0, 60.0, 40.0, 530.0, 3.0, SPECS_BY_NAME['inflation_exponent'].lower, 0.0],
            [20000.0, 2000.0, 50.0, 15000.0, 80.0, 0.25, 2000.0],
        ]
    )
    x = np.vstack([x, extra])
    batch = peak_forces(x, names=names)
    misses = []
    for k, row in enumerate(x):
        s = simulate_drop(OpeningInputs(**dict(zip(names, map(float, row), strict=True)))).summary
        df = abs(batch.peak_force_n[k] / s.peak_force_n - 1.0)
        dt = abs(batch.peak_time_s[k] - s.peak_time_s)
        if df > FORCE_REL or dt > TIME_S:
            misses.append(
                f'{dict(zip(names, row.round(4), strict=True))}: {df:.2e}, {dt * 1e3:.3f} ms'
            )
    assert not misses, '\n'.join(misses)


@pytest.mark.parametrize('n', [0.25, 0.4, 0.7])
def test_small_exponents_meet_the_contract(n):
    """(t/t_f1)^n is singular at t = 0 for n < 1: the graded grid keeps the contract."""
    x = np.array([[200.0, 60.0, 40.0, 530.0, 3.0, n], [2500.0, 300.0, 70.0, 3000.0, 60.0, n]])
    names = ['load_mass_kg', 'canopy_area_m2', 'deploy_speed_mps', 'deploy_altitude_m',
             'deploy_angle_deg', 'inflation_exponent']  # fmt: skip
    batch = peak_forces(x, names=names)
    for k, row in enumerate(x):
        s = simulate_drop(OpeningInputs(**dict(zip(names, map(float, row), strict=True)))).summary
        assert batch.peak_force_n[k] == pytest.approx(s.peak_force_n, rel=FORCE_REL)
        assert batch.peak_time_s[k] == pytest.approx(s.peak_time_s, abs=TIME_S)
