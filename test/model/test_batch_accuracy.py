"""The vectorised batch against the accurate single-drop solver on the Table 4 box."""

import numpy as np
import pytest

from parafoil_sim.model.batch import PAPER_STUDY_INPUTS, peak_forces
from parafoil_sim.model.parameters import InputError, OpeningInputs
from parafoil_sim.model.solver import simulate_drop

# The paper's Table 4, in PAPER_STUDY_INPUTS order.
LOWER = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
UPPER = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])


def table4_samples(n, seed):
    return LOWER + (UPPER - LOWER) * np.random.default_rng(seed).random((n, len(LOWER)))


def solver_peaks(samples):
    force, time = [], []
    for row in samples:
        inputs = OpeningInputs(**dict(zip(PAPER_STUDY_INPUTS, map(float, row), strict=True)))
        summary = simulate_drop(inputs).summary
        force.append(summary.peak_force_n)
        time.append(summary.peak_time_s)
    return np.array(force), np.array(time)


@pytest.fixture(scope='module')
def box_samples():
    x = table4_samples(200, seed=20261214)
    # The corners of the box too, where the extremes of speed, area and altitude meet.
    corners = np.array(
        [[LOWER[j] if (k >> j) & 1 else UPPER[j] for j in range(5)] for k in (0, 31)]
    )
    return np.vstack([x, corners])


def test_batch_matches_solver_on_table4_box(box_samples):
    batch = peak_forces(box_samples)
    force, time = solver_peaks(box_samples)
    relative = np.abs(batch.peak_force_n / force - 1.0)
    print(
        f'max relative force error {relative.max():.2e}, '
        f'max time error {np.abs(batch.peak_time_s - time).max() * 1e3:.3f} ms'
    )
    assert relative.max() < 1e-3
    assert np.abs(batch.peak_time_s - time).max() < 1e-3


def test_chunking_does_not_change_peaks(box_samples):
    whole = peak_forces(box_samples[:60], chunk_size=4096)
    pieces = peak_forces(box_samples[:60], chunk_size=7)
    # Glide step counts are set per chunk, so allow far below the accuracy bound, not bitwise.
    np.testing.assert_allclose(pieces.peak_force_n, whole.peak_force_n, rtol=1e-6)
    np.testing.assert_allclose(pieces.peak_time_s, whole.peak_time_s, atol=1e-6)


def test_progress_counts_every_drop(box_samples):
    counts = []
    peak_forces(box_samples[:50], chunk_size=16, progress=counts.append)
    assert counts == [16, 16, 16, 2]


def test_batch_refuses_values_outside_an_input_range():
    x = table4_samples(5, seed=1)
    x[3, 2] = -1.0
    with pytest.raises(InputError, match='deploy_speed_mps'):
        peak_forces(x)


def test_troposphere_density_is_the_power_law():
    """The definition takes the power as exp(e log1p(-h / h_top)): the power to a few ulp."""
    from parafoil_sim.model import atmosphere

    h = np.linspace(0.0, 10999.0, 5001)
    power = atmosphere.RHO0_KGPM3 * (1.0 - h / atmosphere.TROPOSPHERE_TOP_M) ** (
        atmosphere.TROPOSPHERE_DENSITY_EXPONENT
    )
    scalar = np.array([atmosphere.density_at_kgpm3(float(x)) for x in h])
    np.testing.assert_allclose(scalar, power, rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(atmosphere.density_kgpm3(h), power, rtol=1e-13, atol=0.0)


def test_stratosphere_and_climbing_drops_match_solver():
    # Above 11 km the batch takes the general atmosphere; a drop deployed upwards climbs.
    x = np.array(
        [
            [1500.0, 150.0, 60.0, 15000.0, 40.0],
            [2500.0, 300.0, 80.0, 10900.0, -60.0],
            [1000.0, 100.0, 50.0, 19000.0, 90.0],
        ]
    )
    batch = peak_forces(x)
    force, time = solver_peaks(x)
    np.testing.assert_allclose(batch.peak_force_n, force, rtol=1e-3)
    np.testing.assert_allclose(batch.peak_time_s, time, atol=1e-3)


def test_touchdown_force_counts_like_the_solver():
    # Table 3's 10 m row lands at 0.167 s, before its inflation peak.
    x = np.array([[2500.0, 325.0, 65.0, 10.0, 67.5], [200.0, 60.0, 40.0, 0.0, 30.0]])
    batch = peak_forces(x)
    force, time = solver_peaks(x)
    np.testing.assert_allclose(batch.peak_force_n, force, rtol=1e-3)
    np.testing.assert_allclose(batch.peak_time_s, time, atol=1e-3)
    for row in x:
        inputs = OpeningInputs(**dict(zip(PAPER_STUDY_INPUTS, map(float, row), strict=True)))
        assert simulate_drop(inputs).summary.landed


def test_batch_is_the_plain_python_definition():
    """The compiled parallel kernel and the uncompiled one give the same peaks."""
    from parafoil_sim.model import compiled

    x = table4_samples(4, seed=8)
    fast = peak_forces(x)
    slow = peak_forces(x, engine=compiled.plain_python())
    np.testing.assert_allclose(fast.peak_force_n, slow.peak_force_n, rtol=1e-12)
    np.testing.assert_allclose(fast.peak_time_s, slow.peak_time_s, rtol=1e-12)
