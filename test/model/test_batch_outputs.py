"""The batch's outputs of many drops in one pass: against the closed form, the solver, and
its peak to the bit against ``peak_forces``.
"""

import math

import numpy as np
import pytest
from test_outputs import closed_form_inputs, closed_form_x1

from parafoil_sim.model import batch
from parafoil_sim.model.outputs import OUTPUT_NAMES
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.solver_outputs import solver_outputs


@pytest.mark.parametrize('n', [1.0, 2.0])
def test_opening_shock_factor_is_the_closed_form_without_gravity(no_gravity, monkeypatch, n):
    """As test_outputs' check; the initial stage lasts 8.7 s, so ten times the 80 steps."""
    inputs = closed_form_inputs(n)
    monkeypatch.setattr(batch, 'STEPS_INITIAL_INFLATION', 10 * batch.STEPS_INITIAL_INFLATION)
    row = [[getattr(inputs, name) for name in batch.PAPER_STUDY_INPUTS]]
    many = batch.drop_outputs(np.array(row), base=inputs, glide_duration_s=0.0, engine=no_gravity)
    assert many.column('opening_shock_factor')[0] == pytest.approx(
        closed_form_x1(inputs), rel=1e-3
    )


def _table4_box(count, seed):
    low = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
    high = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])
    return low + (high - low) * np.random.default_rng(seed).random((count, 5))


def test_batch_peak_is_peak_forces_to_the_bit():
    x = _table4_box(512, 21)
    x[:64, 3] = np.linspace(10.0, 300.0, 64)  # some land before full opening or the glide
    peaks = batch.peak_forces(x)
    many = batch.drop_outputs(x)
    assert np.array_equal(many.column('peak_force_n'), peaks.peak_force_n)
    assert np.array_equal(many.column('peak_time_s'), peaks.peak_time_s)
    assert many.undefined('altitude_loss_opening_m').any()
    assert (
        many.undefined('time_to_glide_s').sum() > many.undefined('altitude_loss_opening_m').sum()
    )


def test_batch_outputs_agree_with_the_solver():
    """Over the Table 4 box, some drops landing first: same defined set, values close."""
    x = _table4_box(24, 5)
    x[:8, 3] = np.linspace(40.0, 400.0, 8)
    many = batch.drop_outputs(x)
    tolerance = {
        'peak_force_n': (1e-3, 0.0),
        'peak_time_s': (0.0, 1e-3),
        'peak_load_factor': (1e-3, 0.0),
        'peak_riser_force_n': (1e-3, 0.0),
        'altitude_loss_opening_m': (0.0, 0.01),
        'altitude_loss_to_glide_m': (0.0, 0.05),
        'time_to_glide_s': (0.0, 5e-3),
        'opening_shock_factor': (1e-3, 0.0),
        'dynamic_pressure_at_line_stretch_pa': (1e-12, 0.0),
        'peak_line_force_n': (1e-3, 0.0),
        'snatch_force_n': (1e-3, 0.0),
        'snatch_time_s': (0.0, 1e-3),
        'snatch_duration_s': (0.0, 1e-3),
    }
    for i, row in enumerate(x):
        inputs = OpeningInputs(**dict(zip(batch.PAPER_STUDY_INPUTS, row, strict=True)))
        one = solver_outputs(simulate_drop(inputs)).as_dict()
        for name in OUTPUT_NAMES:
            value = many.column(name)[i]
            if one[name] is None:
                assert math.isnan(value), (i, name)
                continue
            rel, abs_ = tolerance[name]
            assert value == pytest.approx(one[name], rel=rel, abs=abs_), (i, name)


def test_undefined_glide_says_why():
    """Landed before the glide (settled in the window) or not settled in a short window."""
    x = np.array([[200.0, 60.0, 40.0, 15.0, 3.0], [200.0, 60.0, 40.0, 530.0, 3.0]])
    many = batch.drop_outputs(x)
    assert many.undefined('time_to_glide_s').tolist() == [True, False]
    assert many.settled_in_window.tolist() == [True, True]
    short = batch.drop_outputs(x, glide_duration_s=2.0)
    assert short.undefined('time_to_glide_s').tolist() == [True, True]
    assert short.settled_in_window.tolist() == [False, False]


def test_only_what_is_asked_is_followed_and_the_peak_never_changes():
    x = _table4_box(64, 8)
    x[:16, 3] = np.linspace(10.0, 200.0, 16)
    every = batch.drop_outputs(x)
    for asked in (('peak_force_n',), ('peak_riser_force_n',), ('time_to_glide_s',)):
        some = batch.drop_outputs(x, outputs=asked)
        assert np.array_equal(some.column('peak_force_n'), every.column('peak_force_n'))
        assert np.array_equal(some.column('peak_time_s'), every.column('peak_time_s'))
        if asked != ('peak_force_n',):  # the peak alone comes from the peak's own kernel
            assert np.array_equal(
                some.column('altitude_loss_opening_m'),
                every.column('altitude_loss_opening_m'),
                equal_nan=True,
            )
        for name in asked:
            assert np.array_equal(some.column(name), every.column(name), equal_nan=True)
    peak = batch.drop_outputs(x, outputs=('peak_force_n', 'opening_shock_factor'))
    assert np.array_equal(
        peak.column('opening_shock_factor'), every.column('opening_shock_factor')
    )
    for missing in ('time_to_glide_s', 'altitude_loss_opening_m', 'peak_riser_force_n'):
        with pytest.raises(ValueError, match='was not computed'):
            peak.column(missing)


def test_the_peak_kernel_is_the_outputs_loop_compiled_again():
    """One text: batch_peaks is batch_outputs' own code, its followers frozen off (issue 25)."""
    from parafoil_sim.model import compiled, kernels

    for twin in ('batch_peaks', 'drop_peak', 'stage_run'):
        assert not hasattr(kernels, twin), twin
    for engine in (compiled.engine(), compiled.plain_python()):
        copy = getattr(engine.batch_peaks, 'py_func', engine.batch_peaks)
        assert copy.__code__ is kernels.batch_outputs.__code__
        assert copy.__globals__['FOLLOWS_RISER'] is False
        assert copy.__globals__['FOLLOWS_GLIDE'] is False
        assert copy.__globals__['FOLLOWS_LINE'] is False
    assert kernels.FOLLOWS_RISER and kernels.FOLLOWS_GLIDE and kernels.FOLLOWS_LINE
