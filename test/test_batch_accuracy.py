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
        force.append(summary['peak_force_n'])
        time.append(summary['peak_time_s'])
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


def test_fast_troposphere_density_matches_the_atmosphere_module():
    from parafoil_sim.model.atmosphere import density_kgpm3
    from parafoil_sim.model.batch import troposphere_density_kgpm3

    h = np.linspace(0.0, 10999.0, 5001)
    fast = troposphere_density_kgpm3(h, out=np.empty_like(h))
    np.testing.assert_allclose(fast, density_kgpm3(h), rtol=1e-13, atol=0.0)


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
        assert simulate_drop(inputs).summary['landed']


def test_buffered_kernel_is_the_component_form_of_the_equations():
    """The batch's in-place RK4 slopes and force equal dynamics.component_derivatives."""
    from parafoil_sim.model import batch
    from parafoil_sim.model.dynamics import (
        component_derivatives,
        DropConstants,
        force_from_direction_n,
        Stage,
    )

    rng = np.random.default_rng(11)
    n = 64
    values = OpeningInputs().as_dict()
    values.update(
        load_mass_kg=rng.uniform(1000, 4000, n),
        canopy_area_m2=rng.uniform(100, 400, n),
        deploy_speed_mps=rng.uniform(50, 80, n),
    )
    c, _, _ = batch._constants(values)
    speed, theta = rng.uniform(10, 80, n), rng.uniform(-1.2, 1.5, n)
    for troposphere, h in ((True, rng.uniform(0, 10000, n)), (False, rng.uniform(0, 20000, n))):
        y = np.array([speed * np.cos(theta), speed * np.sin(theta), h])
        kernel = batch._Kernel(n, c, troposphere=troposphere)
        for stage in Stage:
            t = DropConstants.stage_start_s(c, stage) + 0.3 * c.t_f1_s
            k = np.empty((3, n))
            force = np.empty(n)
            drag, lift = kernel.areas(stage, t)
            kernel.slope(y, drag, lift, k)
            kernel.opening_force(y, drag, out=force)
            du, dw, dh, dv = component_derivatives(stage, t, y[0], y[1], y[2], c)
            np.testing.assert_allclose(k[0], du, rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(k[1], dw, rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(k[2], dh, rtol=1e-15)
            expected = force_from_direction_n(dv, y[0] / speed, y[1] / speed, c.load_mass_kg)
            np.testing.assert_allclose(force, expected, rtol=1e-12)
