"""Every point of the input box either is refused, naming an input, or gives a drop that ends.

Property-based (hypothesis) over the whole box of :data:`INPUT_SPECS` and the node's
:data:`SETTING_SPECS` (``glide_duration_s``), bounds and extremes included: hypothesis draws
the endpoints, the smallest positive float above an open zero and values in between. Each of
the three engines, through its public function only, must then either refuse the point with
an :class:`InputError` that names an input, or finish the drop within :data:`BUDGET_S` of wall
time with finite numbers: the solver (``simulate_drop``), the stepper (``OpeningStepper``
advanced to the end of the window with the node's steps) and the batch (``peak_forces``).
The rigid body (``RigidBodyStepper``) must land, finite, under a held brake command.

The budget is a hang detector, not a timing: some 20 times the slowest drop of the box seen on
this shared machine under load (about 3 s: a batch chunk of stiff drops, or a 300 s opening
stepped at 5 ms). Timings live in bench/.
The runs are derandomised (the same examples every run) and keep no example database.
"""

import contextlib
import math
import os
import signal
import subprocess

from hypothesis import event, example, given, HealthCheck, Phase, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.parameters import (
    INPUT_SPECS,
    InputError,
    OpeningInputs,
    SPECS_BY_NAME,
    WING_LOADING_BOUNDS_KGPM2,
)
from parafoil_sim.model.rigid_stepper import RigidBodyStepper
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.stepper import GLIDE_STEP_S, opening_step_s, OpeningStepper
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import DropSettings, SETTINGS_BY_NAME

#: Wall time one drop may take before the example fails, s (a hang detector; see above).
BUDGET_S = 60.0
NAMES = tuple(spec.name for spec in INPUT_SPECS)


def engine_settings(max_examples):
    """The settings of every test here, with its number of examples."""
    return settings(
        max_examples=max_examples,
        deadline=None,  # the budget is enforced by an alarm instead, so that a hang fails too
        derandomize=True,
        database=None,
        phases=(Phase.explicit, Phase.generate),  # a failure is reported as found, unshrunk
        suppress_health_check=[HealthCheck.too_slow],
    )


def value_in(spec):
    """Floats anywhere in the bound of ``spec``, its endpoints drawn often."""
    inside = st.floats(
        min_value=spec.lower,
        max_value=spec.upper,
        exclude_min=spec.lower_open,
        exclude_max=spec.upper_open,
        allow_nan=False,
        allow_infinity=False,
    )
    bounds = ((spec.lower, spec.lower_open), (spec.upper, spec.upper_open))
    ends = [bound for bound, is_open in bounds if not is_open]
    if spec.lower_open and spec.lower == 0.0:
        ends.append(5e-324)  # the smallest positive float
    return st.one_of(st.sampled_from(ends), inside) if ends else inside


BOX = st.fixed_dictionaries({spec.name: value_in(spec) for spec in INPUT_SPECS})


@st.composite
def flying(draw):
    """A point of the box whose load is set from a wing loading drawn within its bounds."""
    values = draw(BOX)
    lower, upper = WING_LOADING_BOUNDS_KGPM2
    loading = draw(st.one_of(st.sampled_from([lower, upper]), st.floats(lower, upper)))
    load = SPECS_BY_NAME['load_mass_kg']
    mass = loading * values['canopy_area_m2'] - values['parafoil_mass_kg']
    values['load_mass_kg'] = min(max(mass, load.lower), load.upper)
    return values


#: Every point of the box, and as often points that fly (independent draws of mass and area
#: mostly break the wing-loading bound).
INPUTS = st.one_of(BOX, flying())
GLIDE = value_in(SETTINGS_BY_NAME['glide_duration_s'])


@contextlib.contextmanager
def budget(seconds=BUDGET_S):
    """Fail the example with TimeoutError if the block runs longer than ``seconds``."""

    def expire(signum, frame):
        raise TimeoutError(f'the drop took more than {seconds:g} s of wall time')

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def names_an_input(error):
    text = str(error)
    return any(name in text for name in (*SPECS_BY_NAME, *SETTINGS_BY_NAME))


def inputs_or_refusal(values):
    """The validated inputs, or None after checking that the refusal names an input."""
    try:
        inputs = OpeningInputs(**values)
    except InputError as error:
        assert names_an_input(error), error
        event('refused')
        return None
    event('flies')
    return inputs


def finite(*values):
    return all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in values)


@pytest.fixture(scope='module', autouse=True)
def warm_engines():
    # First calls import and, where an engine compiles, compile: not part of any budget.
    inputs = OpeningInputs()
    simulate_drop(inputs, glide_duration_s=1.0)
    OpeningStepper(inputs).advance_to(0.01)
    peak_forces(np.array([[getattr(inputs, n) for n in NAMES]]), names=NAMES)


@engine_settings(100)
@given(values=INPUTS, glide_s=GLIDE)
def test_solver_refuses_or_ends(values, glide_s):
    inputs = inputs_or_refusal(values)
    if inputs is None:
        return
    with budget():
        result = simulate_drop(inputs, glide_duration_s=glide_s)
    # t_f2 as flown (a reefed drop's is timed at disreef; None if it landed before)
    t_f2 = result.summary.t_f2_s
    end_s = math.inf if t_f2 is None else t_f2 + glide_s
    assert result.time_s[0] == 0.0 and result.time_s[-1] <= end_s * (1 + 1e-12)
    assert finite(result.velocity_mps, result.path_angle_rad, result.altitude_m)
    assert finite(result.opening_force_n) and np.max(result.opening_force_n) > 0.0
    # It ends at the end of the window or on the ground, never before for no reason.
    assert (
        math.isclose(result.time_s[-1], end_s, rel_tol=1e-9)
        or result.altitude_m[-1] < inputs.ground_altitude_m + 1e-6
    )


@engine_settings(50)
@given(values=INPUTS, glide_s=GLIDE)
def test_stepper_refuses_or_ends(values, glide_s):
    inputs = inputs_or_refusal(values)
    if inputs is None:
        return
    # the node's steps; t_f2 (and so the window) is known from disreef on
    stepper = OpeningStepper(inputs, step_s=opening_step_s(inputs), glide_step_s=GLIDE_STEP_S)
    with budget():
        sample = stepper.advance_to(stepper.t_r1_s)
        end_s = stepper.t_f2_s + glide_s
        if not sample.landed:
            sample = stepper.advance_to(stepper.t_f2_s)
            sample = stepper.advance_to(end_s)
    assert sample.landed or sample.time_s == end_s
    state = (sample.velocity_mps, sample.path_angle_rad, sample.altitude_m, sample.downrange_m)
    assert finite(*state, sample.opening_force_n)


@engine_settings(50)
@given(rows=st.lists(INPUTS, min_size=1, max_size=3), glide_s=GLIDE)
def test_batch_refuses_or_ends(rows, glide_s):
    x = np.array([[row[name] for name in NAMES] for row in rows])
    try:
        with budget():
            peaks = peak_forces(x, names=NAMES, glide_duration_s=glide_s)
    except InputError as error:
        assert names_an_input(error), error
        # A refusal is right only if some row is itself refused.
        assert any(inputs_or_refusal(row) is None for row in rows), error
        return
    assert all(inputs_or_refusal(row) is not None for row in rows)
    assert finite(peaks.peak_force_n, peaks.peak_time_s)
    assert np.all(peaks.peak_force_n > 0.0)


@engine_settings(40)
@given(values=INPUTS, glide_s=GLIDE)
def test_node_drop_passes_every_phase_and_ends(values, glide_s):
    # The node's own loop, on a simulated wall clock at the fastest real-time factor.
    inputs = inputs_or_refusal(values)
    if inputs is None:
        return
    drop = DropSettings(inputs=inputs, glide_duration_s=glide_s, real_time_factor=100.0)
    order = ['initial_inflation', 'filling', 'gliding']
    if inputs.reefing_drag_area_ratio > 0.0:
        order[1:1] = ['reefed', 'disreef']
    session = DropSession(drop, wall_start_s=0.0, epoch_ns=0)
    phases, wall_s = [], 0.0
    with budget():
        while not session.finished:
            phases.extend(session.tick(wall_s).phases)
            wall_s += drop.period_s
    if phases[-1] == 'landed':
        assert phases[:-1] == order[: len(phases) - 1]
    else:
        assert phases == [*order, 'idle']


@st.composite
def rigid_drops(draw):
    """A flying point of the box with the checks on combinations met (most then fly): the
    apparent mass 0 or 1, the ground not above the deploy point, no snatch without a canopy
    mass, a reefed stage only where its ratio lies between the initial and spread ones."""
    values = draw(flying())
    values['apparent_mass'] = draw(st.sampled_from([0.0, 1.0]))
    values['ground_altitude_m'] = min(values['ground_altitude_m'], values['deploy_altitude_m'])
    if values['parafoil_mass_kg'] == 0.0:
        values['snatch_speed_mps'] = 0.0
    ratio = values['reefing_drag_area_ratio']
    low, high = values['drag_area_initial_ratio'], values['drag_area_spread_ratio']
    if not (low < ratio < high and values['reefing_duration_s'] > 0.0):
        values['reefing_drag_area_ratio'] = values['reefing_duration_s'] = 0.0
    return values


#: Found by the test below (100 examples): full opening 1 m above the ground, the load (4 m
#: below O on an 81 m span) under it; the body flew underground for ever.
UNDERGROUND_START = {
    'CLa': 2.2631283789199,
    'Cm0': -2.225073858507203e-309,
    'canopy_area_m2': 1314.680868716731,
    'drag_area_spread_ratio': 2.0,
    'payload_drag_area_ratio': 0.8604619697955769,
    'parafoil_mass_kg': 1999.9999999999998,
    'deploy_speed_mps': 300.0,
    'Clda': 0.02460434575206419,
    'Cnr': -1.49,
    'reefing_duration_s': 0.0,
    'aspect_ratio': 5.0,
    'inflation_exponent': 0.5042963072898232,
    'brake_lift_gain': 0.0,
    'ground_altitude_m': 0.0,
    'CYb': -2.0,
    'line_damping_ratio': 0.2492758013542362,
    'load_mass_kg': 1.0,
    'CDa2': 0.0,
    'lift_area_full_ratio': 1.4651002683391348,
    'apparent_mass': 1.0,
    'lambda_filling': 0.1,
    'Clp': -3.4685164815946052,
    'CLds': -0.4005126554007793,
    'max_bank_deg': 37.526734870741514,
    'bank_time_constant_s': 0.05,
    'drag_area_initial_ratio': 0.1,
    'CD0': 0.43915721250981177,
    'line_stiffness_n_per_m': 72665503.82209115,
    'lambda_disreef': 0.5,
    'CL0': -0.5,
    'CDds': 0.8255153038158596,
    'Cnda': 0.1,
    'deploy_altitude_m': 0.0,
    'brake_drag_gain': 0.0,
    'lambda_initial': 0.5,
    'reefing_drag_area_ratio': 0.0,
    'Cmq': -7.319759129310032,
    'snatch_speed_mps': 0.0,
    'Cma': -4.690746749720867,
    'line_length_ratio': 1.2795251557841005,
    'drag_area_full_ratio': 0.33530660020631564,
    'deploy_angle_deg': -11.494570069741613,
}


@engine_settings(30)
@given(values=rigid_drops(), left=st.floats(0.0, 1.0), right=st.floats(0.0, 1.0))
@example(values=UNDERGROUND_START, left=0.0, right=0.9924547709963094)
def test_rigid_body_drop_lands_finite(values, left, right):
    # Flown to the ground under a held brake command, however violent its swing after full
    # opening (issue 26: a body that turned over ended non-finite with Euler angles).
    inputs = inputs_or_refusal(values)
    if inputs is None:
        return
    stepper = RigidBodyStepper(inputs)
    stepper.set_command(left, right)
    with budget():
        sample = stepper.advance_to(1e6)  # long past the slowest drop's touchdown
    assert sample.landed
    assert finite(sample.velocity_mps, sample.altitude_m, sample.east_m, sample.north_m)
    assert finite(sample.opening_force_n, getattr(sample, 'body_state', ()))


def test_a_glide_of_zero_is_refused_naming_it():
    # 0 skipped the gliding phase; the bound now keeps every drop's phase sequence complete.
    with pytest.raises(InputError, match=r'glide_duration_s = 0 s is outside \[0.1, 3600\] s'):
        DropSettings(glide_duration_s=0.0)


@pytest.mark.parametrize(
    'option,value,name',
    [
        ('--load-mass-kg', '1e-6', 'load_mass_kg'),  # a traceback before the bounds
        ('--deploy-speed-mps', '5e-324', 'deploy_speed_mps'),  # 'math domain error' before
        ('--lambda-initial', '1e308', 'lambda_initial'),  # an infinite t_f1 before
    ],
)
def test_command_line_refuses_the_inputs_of_the_issue_in_one_line(venv_bin, option, value, name):
    result = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), option, value, '--json'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2, result.stderr
    assert result.stdout == '' and 'Traceback' not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0], result.stderr


@pytest.mark.parametrize('angle_deg', [-1e-220, 0.0, -5.0])
def test_a_drop_from_the_ground_lands_when_the_solver_says(angle_deg):
    # Found by the search above: deployed at h = 0 level or climbing, the stepper never saw
    # the ground again (it looked for a crossing from above) and flew underground to overflow.
    inputs = OpeningInputs(deploy_altitude_m=0.0, deploy_angle_deg=angle_deg)
    result = simulate_drop(inputs)
    sample = OpeningStepper(inputs, step_s=1e-3).advance_to(inputs.t_f2_s + 10.0)
    assert sample.landed and sample.altitude_m == 0.0
    assert result.altitude_m[-1] < 1e-6
    assert math.isclose(sample.time_s, result.time_s[-1], abs_tol=1e-6)
