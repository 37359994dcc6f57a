"""A ground above sea level (`ground_altitude_m`): touchdown there, in every engine.

The identity used throughout: the ground does not enter the equations of motion, only where
a drop ends. So a drop over a ground at G is, up to its touchdown, the same drop over the sea
(ground 0) deployed at the same altitude, and it ends exactly where that one passes through
G. The reference is the sea-level drop, which never reads the ground's value.
"""

import numpy as np
import pytest

from parafoil_sim.envelope.search import find_envelope
from parafoil_sim.model import compiled
from parafoil_sim.model.batch import drop_outputs, peak_forces
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.solver_outputs import solver_outputs
from parafoil_sim.model.stepper import OpeningStepper

GROUND_M = 1500.0
#: Deployed 5 m above a ground at 1500 m: it lands before full open (the opening costs 7.6 m).
LOW = OpeningInputs(deploy_altitude_m=GROUND_M + 5.0, ground_altitude_m=GROUND_M)


def test_the_solver_lands_on_the_ground_where_the_sea_level_drop_passes_through_it():
    over_ground = simulate_drop(LOW)
    over_sea = simulate_drop(LOW.replace(ground_altitude_m=0.0))
    assert over_ground.summary.landed and not over_sea.summary.landed
    t_land = over_ground.summary.final_time_s
    assert over_ground.summary.final_altitude_m == pytest.approx(GROUND_M, abs=1e-6)
    # the sea-level drop at that time is at the ground's altitude, same speed and angle
    speed, angle, altitude, _ = over_sea.state_at(t_land)
    assert altitude == pytest.approx(GROUND_M, abs=1e-6)
    assert over_ground.summary.final_speed_mps == pytest.approx(speed, rel=1e-9)
    assert np.radians(over_ground.summary.final_path_angle_deg) == pytest.approx(angle, abs=1e-9)


def test_the_stepper_lands_on_the_ground_at_the_solvers_time():
    solver = simulate_drop(LOW).summary
    stepper = OpeningStepper(LOW, step_s=1e-3)
    sample = stepper.advance_to(60.0)
    assert stepper.landed
    assert sample.altitude_m == GROUND_M
    assert sample.time_s == pytest.approx(solver.final_time_s, abs=1e-6)


def test_a_drop_deployed_on_the_ground_ends_at_once():
    on_ground = OpeningInputs(deploy_altitude_m=GROUND_M, ground_altitude_m=GROUND_M)
    assert simulate_drop(on_ground).summary.final_time_s == 0.0
    assert OpeningStepper(on_ground).landed


def test_the_batch_sees_the_ground_as_a_column_and_from_the_base():
    """Peak and the outputs a low drop misses, by column and by base, as the solver's."""
    solver = solver_outputs(simulate_drop(LOW))
    assert solver.altitude_loss_opening_m is None  # lands before full open
    names = ('deploy_altitude_m', 'ground_altitude_m')
    x = np.array([[GROUND_M + 5.0, GROUND_M], [GROUND_M + 5.0, 0.0]])
    out = drop_outputs(x, names=names, outputs=('peak_force_n', 'altitude_loss_opening_m'))
    assert out.undefined('altitude_loss_opening_m').tolist() == [True, False]
    assert out.column('peak_force_n')[0] == pytest.approx(solver.peak_force_n, rel=1e-3)
    by_base = peak_forces(x[:1, :1], names=names[:1], base=LOW)
    assert by_base.peak_force_n[0] == out.column('peak_force_n')[0]


def test_a_ground_above_a_batch_rows_deploy_altitude_is_refused_naming_the_row():
    x = np.array([[2000.0, 1000.0], [900.0, 1000.0]])
    with pytest.raises(ValueError, match='row 1: ground_altitude_m = 1000 m is above'):
        peak_forces(x, names=('deploy_altitude_m', 'ground_altitude_m'))


def test_the_envelope_over_a_high_ground_is_in_altitude_above_it():
    """The solver agrees: from the found height above the ground it glides, 1 m lower not."""
    base = OpeningInputs(deploy_altitude_m=GROUND_M, ground_altitude_m=GROUND_M)
    envelope = find_envelope((40.0,), (3.0,), (200.0,), base)
    (cell,) = envelope.cells
    above = cell.min_altitude_m
    assert 20.0 < above < 500.0

    def glides(height_m):
        outputs = solver_outputs(
            simulate_drop(base.replace(deploy_altitude_m=GROUND_M + height_m))
        )
        return outputs.altitude_loss_opening_m is not None and outputs.time_to_glide_s is not None

    assert glides(above) and not glides(above - 1.0)


def test_the_compiled_and_plain_engines_agree_on_the_touchdown():
    plain = simulate_drop(LOW, engine=compiled.plain_python()).summary
    fast = simulate_drop(LOW).summary
    assert plain.final_time_s == pytest.approx(fast.final_time_s, rel=1e-12)
