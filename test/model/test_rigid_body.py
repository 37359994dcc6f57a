"""The rigid-body descent (rigid_body.md) against an oracle, physical identities and figures.

The oracle (test/rigid_body_oracle.py) shares no code with the package: the spec's
equations in matrix form, DOP853 at rtol 1e-11. The identities come from mechanics (momentum,
Galilean invariance, mirror symmetry, the kinematics of a steady turn, a trim), the figures
from Yakimenko's small system.
"""

import math

import numpy as np
from oracle import density
import pytest
import rigid_body_oracle

from parafoil_sim.flight_loop import Flight
from parafoil_sim.model import compiled, OpeningInputs
from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import InputError
from parafoil_sim.model.plant import make_plant
from parafoil_sim.model.rigid_body import RigidConstants, TRUTH_RISER_FORCE
from parafoil_sim.model.rigid_stepper import RigidBodySample, RigidBodyStepper
from parafoil_sim.model.rigid_trim import rigid_trim
from parafoil_sim.model.stepper import DEFAULT_STEP_S

G = 9.80665  # m/s^2, standard gravity (3rd CGPM, 1901)
#: A brake schedule over two minutes after full opening: turns both ways, symmetric brake.
SCHEDULE = (
    (10.0, 0.0, 1.0),
    (30.0, 0.6, 0.6),
    (50.0, 0.8, 0.1),
    (80.0, 0.0, 0.0),
    (95.0, 0.3, 0.9),
)
FLIGHT_S = 120.0


def fly_stepper(inputs, guided=None, schedule=SCHEDULE, duration_s=FLIGHT_S, mirror=False):
    """The stepper through the opening and ``duration_s`` after full opening, by ``schedule``."""
    stepper = RigidBodyStepper(inputs, guided)
    t2 = inputs.t_f2_s
    for t, left, right in schedule:
        stepper.advance_to(t2 + t)
        stepper.set_command(*((right, left) if mirror else (left, right)))
    return stepper, stepper.advance_to(t2 + duration_s)


@pytest.fixture(scope='module')
def engine():
    return compiled.engine()


def oracle_flight(values, schedule, duration_s):
    """The stepper's and the oracle's flights from one start just after full opening."""
    inputs = OpeningInputs(**values)
    stepper, end = fly_stepper(inputs, schedule=schedule, duration_s=duration_s)
    start = RigidBodyStepper(inputs)
    start.advance_to(inputs.t_f2_s + 1e-9)  # the switch to the body
    y0, t0 = start.state, start.time_s
    x0 = rigid_body_oracle.oracle_state(y0)
    rows = [(inputs.t_f2_s + t, left, right) for t, left, right in schedule]
    t, x, _, body = rigid_body_oracle.fly(values, x0, t0, inputs.t_f2_s + duration_s, rows)
    return stepper, end, (t, x, body)


#: The default drop (60 m^2, 200 kg) and the smallest canopy the box flies at its lowest wing
#: loading (3 kg under 1.5 m^2: a span of 1.9 m, the fastest swing).
CASES = {
    'default': {},
    'small': {'load_mass_kg': 3.0, 'canopy_area_m2': 1.5, 'deploy_speed_mps': 15.0},
}


@pytest.fixture(scope='module', params=list(CASES))
def two_minutes(request):
    return oracle_flight(CASES[request.param], SCHEDULE, FLIGHT_S)[1:]


def test_stepper_agrees_with_the_oracle_after_two_minutes(two_minutes):
    end, (t, x, _) = two_minutes
    y = np.array(end.body_state)
    assert end.time_s == pytest.approx(t, abs=1e-9) and not end.landed
    position = np.array([y[0], y[1], -y[2]])
    assert np.max(np.abs(position - x[:3])) < 0.1  # the contract; measured 6e-7 and 1e-6 m
    # the Euler angles of the body's quaternion against the oracle's integrated ones
    angles = rigid_body_oracle.oracle_state(y)[3:6]
    assert np.max(np.abs(rigid_body_oracle.angle_difference(angles, x[3:6]))) < 1e-6
    assert np.max(np.abs(y[7:13] - x[6:12])) < 1e-6


def test_the_load_lands_where_the_oracle_lands_it():
    values = {'deploy_altitude_m': 150.0}
    schedule = ((5.0, 0.0, 1.0), (20.0, 0.7, 0.7), (30.0, 0.9, 0.0))
    stepper, end, (t, x, body) = oracle_flight(values, schedule, 200.0)
    assert end.landed and t < OpeningInputs(**values).t_f2_s + 200.0  # both landed
    assert end.time_s == pytest.approx(t, abs=1e-6)
    k = stepper.kinematics.at(end)
    load = x[:3] + rigid_body_oracle.euler_matrix(*x[3:6]) @ body.W
    assert (k.north_m, k.east_m) == pytest.approx((load[0], load[1]), abs=1e-4)
    assert k.altitude_m == pytest.approx(0.0, abs=1e-9) and -load[2] == pytest.approx(
        0.0, abs=1e-6
    )


def test_the_body_starts_from_the_point_mass_at_full_opening():
    inputs = OpeningInputs()
    guided = GuidedInputs(track_heading_deg=40.0, wind_east_mps=2.0)
    rigid, point = RigidBodyStepper(inputs, guided), GuidedStepper(inputs, guided)
    t2 = inputs.t_f2_s
    before = rigid.advance_to(t2)
    assert not isinstance(before, RigidBodySample)  # t_f2 belongs to filling
    assert before == point.advance_to(t2)  # the opening is the point mass's, to the bit
    assert rigid.state is None
    rigid.advance_to(t2 + 1e-12)  # the first step of the body
    x = rigid_body_oracle.oracle_state(rigid.state)  # the Euler angles of the quaternion
    v, theta = before.velocity_mps, before.path_angle_rad
    expected = [before.north_m, before.east_m, -before.altitude_m, 0.0, 0.0, before.heading_rad]
    expected += [v * math.cos(theta), 0.0, v * math.sin(theta), 0.0, 0.0, 0.0]
    assert x == pytest.approx(expected, abs=1e-6)


def _stripped(gravity=True):
    """Constants of the default drop with every aerodynamic term off (and gravity, unless)."""
    c = RigidConstants.from_inputs(OpeningInputs())
    zero = dict.fromkeys(('CL0', 'CLa', 'CLds', 'CD0', 'CDa2', 'CDds', 'CYb'), 0.0)
    zero.update(dict.fromkeys(('Clp', 'Clda', 'Cm0', 'Cma', 'Cmq', 'Cnr', 'Cnda'), 0.0))
    return c._replace(load_drag_area_m2=0.0, gravity_mps2=G if gravity else 0.0, **zero)


def test_momentum_is_conserved_without_aerodynamics_and_gravity():
    # The generalized mass is taken at the current density: held constant here (the
    # equations' own density, overridden in an uncompiled build), the identity is exact.
    rho = 1.1
    plain = compiled.build({'density_at_kgpm3': lambda h: rho}, cache=False, python=True)
    c = _stripped(gravity=False)
    g = GuidedInputs().constants(OpeningInputs())
    attitude = rigid_body_oracle.quaternion_of_euler(0.2, -0.1, 0.7)
    y = np.array([0.0, 0.0, 500.0, *attitude, 8.0, 1.0, 3.0, 0.3, -0.2, 0.4, 0.0])
    mass = c.rigid_mass + rho * c.apparent_per_density
    assert np.ptp(np.diag(mass)[:3]) > 1.0  # the apparent mass makes the body anisotropic

    def momenta(y):
        rot = rigid_body_oracle.quaternion_matrix(y[3:7])
        mom = mass @ y[7:13]
        linear = rot @ mom[:3]
        position = np.array([y[0], y[1], -y[2]])
        return linear, rot @ mom[3:] + np.cross(position, linear)

    linear0, angular0 = momenta(y)
    errors = []
    for step_s in (1e-2, 5e-3):
        _, y1, _, _ = plain.rigid_advance(0.0, y, False, 10.0, step_s, c, g, 0.3, 0.7)
        linear1, angular1 = momenta(y1)
        errors.append(
            (
                np.linalg.norm(linear1 - linear0) / np.linalg.norm(linear0),
                np.linalg.norm(angular1 - angular0) / np.linalg.norm(angular0),
            )
        )
    assert max(errors[1]) < 1e-6  # measured 1.7e-7 after 10 s of tumbling
    # what is left is RK4's truncation (fourth order), not the equations: 16 times less
    assert errors[0][0] / errors[1][0] > 12.0 and errors[0][1] / errors[1][1] > 12.0
    assert np.ptp(y1[10:13] - y[10:13]) > 0.5  # the body did tumble


def test_a_constant_wind_moves_the_ground_track_by_w_t_and_nothing_else():
    inputs = OpeningInputs()
    still = fly_stepper(inputs, duration_s=40.0)[1]
    wind = GuidedInputs(wind_east_mps=4.0, wind_north_mps=-3.0)
    windy = fly_stepper(inputs, wind, duration_s=40.0)[1]
    a, b = np.array(still.body_state), np.array(windy.body_state)
    t = still.time_s
    assert b[0] - a[0] == pytest.approx(-3.0 * t, abs=1e-8)
    assert b[1] - a[1] == pytest.approx(4.0 * t, abs=1e-8)
    assert np.max(np.abs(b[2:] - a[2:])) < 1e-9


def test_a_left_brake_schedule_flies_the_mirror_of_the_right_one():
    inputs = OpeningInputs()
    right = np.array(fly_stepper(inputs, duration_s=60.0)[1].body_state)
    left = np.array(fly_stepper(inputs, duration_s=60.0, mirror=True)[1].body_state)
    # heading 0: east; the quaternion's e1 and e3 (roll and yaw); v; p and r
    flip = np.array([1, -1, 1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1])
    assert np.max(np.abs(left - flip * right)) < 1e-9
    assert abs(right[1]) > 10.0  # it did turn


@pytest.fixture(scope='module')
def steady_turn():
    inputs = OpeningInputs()
    stepper, _ = fly_stepper(inputs, schedule=((0.0, 0.0, 1.0),), duration_s=150.0)
    return stepper


def test_a_steady_turn_obeys_the_kinematics_of_a_turn(steady_turn, engine):
    # Steady but for the air thickening as the body sinks (2.4 m/s: rho grows 2.5e-4 /s),
    # which leaves rates of change of about 1e-5: the identities hold to that.
    y = steady_turn.state
    c, g = steady_turn.constants, steady_turn.guided_constants
    k = engine.rigid_slopes(-1, y, c, g, 0.0, 1.0)
    # the Euler angles of the body's quaternion and their rates (the oracle's kinematics)
    angles, omega = rigid_body_oracle.oracle_state(y)[3:6], y[10:13]
    euler_rates = rigid_body_oracle.euler_rates(angles, omega)
    assert np.max(np.abs(euler_rates[:2])) < 1e-4 and np.max(np.abs(k[10:13])) < 1e-4  # steady
    phi, theta, yaw_rate = angles[0], angles[1], euler_rates[2]
    assert yaw_rate > 0.02  # a right turn
    # the body turns about the vertical at the yaw rate: omega = yaw_rate R' (0, 0, 1)
    expected = yaw_rate * np.array(
        [-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)]
    )
    assert omega == pytest.approx(expected, rel=1e-3, abs=2e-5)
    # the horizontal velocity turns with it: centripetal acceleration yaw_rate * V_h
    rot = rigid_body_oracle.quaternion_matrix(y[3:7])
    velocity = rot @ y[7:10]
    accel = rot @ (k[7:10] + np.cross(omega, y[7:10]))
    assert math.hypot(*accel[:2]) == pytest.approx(yaw_rate * math.hypot(*velocity[:2]), rel=1e-3)


def test_zero_brakes_settle_to_a_trim_and_stay():
    inputs = OpeningInputs()
    stepper, sample = fly_stepper(inputs, schedule=(), duration_s=80.0)
    y80, rho80 = stepper.state, density(stepper.state[2])
    y110 = np.array(stepper.advance_to(stepper.time_s + 30.0).body_state)
    rho110 = density(y110[2])
    x80, x110 = rigid_body_oracle.oracle_state(y80), rigid_body_oracle.oracle_state(y110)
    assert np.max(np.abs(y80[10:13])) < 1e-6  # no rates
    assert x110[4] == pytest.approx(x80[4], abs=1e-6)  # the same pitch
    assert math.atan2(y110[9], y110[7]) == pytest.approx(math.atan2(y80[9], y80[7]), abs=1e-6)
    # the same dynamic pressure: the trim's speed goes as 1 / sqrt(rho)
    speed80, speed110 = np.linalg.norm(y80[7:10]), np.linalg.norm(y110[7:10])
    assert rho110 * speed110**2 == pytest.approx(rho80 * speed80**2, rel=1e-4)
    assert x80[3] == 0.0 and x80[5] == 0.0  # wings level on the heading


def test_the_swing_after_the_opening_shows_in_the_pitch_rate():
    inputs = OpeningInputs()
    stepper = RigidBodyStepper(inputs)
    rates = [
        stepper.advance_to(inputs.t_f2_s + t).body_rates_radps[1] for t in np.arange(0.1, 10, 0.1)
    ]
    assert max(abs(q) for q in rates) > 0.02
    assert min(rates) < 0.0 < max(rates)  # it swings both ways


# --- Yakimenko's small system: the published figures ---------------------------------


def _yakimenko():
    """The spec's defaults on 2.2 kg under 1.5 m^2 (1.47 kg/m^2: inside the wing-loading
    bound since issue 26, below its old 2)."""
    return RigidConstants.from_inputs(OpeningInputs(load_mass_kg=2.2, canopy_area_m2=1.5))


@pytest.fixture(scope='module')
def yakimenko_trims(engine):
    """Trims at zero and at full right brake, near sea level (from 100 m, 60 s each)."""
    c = _yakimenko()
    g = GuidedInputs().constants(OpeningInputs())
    c = c._replace(ground_altitude_m=-1000.0)
    y = np.zeros(14)
    y[2], y[3], y[7], y[9] = 100.0, 1.0, 4.7, 1.4  # level: the quaternion (1, 0, 0, 0)
    _, glide, _, _ = engine.rigid_advance(0.0, y, False, 60.0, 0.01, c, g, 0.0, 0.0)
    _, turn, _, _ = engine.rigid_advance(60.0, glide.copy(), False, 120.0, 0.01, c, g, 0.0, 1.0)
    return glide, engine.rigid_slopes(-1, glide, c, g, 0.0, 0.0), turn


def test_yakimenko_glides_near_4_7_mps_and_sinks_near_1_4_mps(yakimenko_trims):
    glide, k, _ = yakimenko_trims
    assert abs(glide[2]) < 50.0  # near sea level
    assert math.hypot(k[0], k[1]) == pytest.approx(4.7, rel=0.05)  # measured 4.72
    assert -k[2] == pytest.approx(1.4, rel=0.05)  # measured 1.44


def test_yakimenko_turns_near_0_22_radps_at_full_asymmetric_brake(yakimenko_trims):
    _, _, turn = yakimenko_trims
    angles = rigid_body_oracle.oracle_state(turn)[3:6]
    yaw_rate = rigid_body_oracle.euler_rates(angles, turn[10:13])[2]
    assert yaw_rate == pytest.approx(0.22, rel=0.05)  # measured 0.216


# --- The plant's seam ------------------------------------------------------------------


def test_make_plant_flies_the_descent_model_chosen():
    inputs, guided = OpeningInputs(), GuidedInputs()
    assert isinstance(make_plant(inputs, guided, DEFAULT_STEP_S), GuidedStepper)
    plant = make_plant(inputs, guided, DEFAULT_STEP_S, 'rigid_body')
    assert isinstance(plant, RigidBodyStepper)
    with pytest.raises(InputError, match="descent_model = 'rigid' is not one of point_mass"):
        make_plant(inputs, guided, DEFAULT_STEP_S, 'rigid')


def test_apparent_mass_is_0_or_1():
    OpeningInputs(apparent_mass=0.0)
    with pytest.raises(InputError, match='apparent_mass = 0.5 must be 0 or 1'):
        OpeningInputs(apparent_mass=0.5)


def test_the_truth_is_the_bodys_at_the_load():
    inputs = OpeningInputs()
    stepper, end = fly_stepper(inputs)
    k = stepper.kinematics.at(end)
    y = np.array(end.body_state)
    rot = rigid_body_oracle.quaternion_matrix(y[3:7])
    c = stepper.constants
    w_ned = np.array([y[0], y[1], -y[2]]) + rot @ np.array([0.0, 0.0, c.load_z_m])
    assert (k.north_m, k.east_m, k.altitude_m) == pytest.approx(
        (w_ned[0], w_ned[1], -w_ned[2]), abs=1e-9
    )
    # parafoil (FLU) axes in map (ENU) from the oracle's own rotation
    enu = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]]) @ rot @ np.diag([1, -1, -1])
    assert np.array(k.body_axes) == pytest.approx(enu.T, abs=1e-12)
    x, yq, z, w = k.orientation_xyzw
    quat = np.array(
        [
            [1 - 2 * (yq * yq + z * z), 2 * (x * yq - z * w), 2 * (x * z + yq * w)],
            [2 * (x * yq + z * w), 1 - 2 * (x * x + z * z), 2 * (yq * z - x * w)],
            [2 * (x * z - yq * w), 2 * (yq * z + x * w), 1 - 2 * (x * x + yq * yq)],
        ]
    )
    assert quat == pytest.approx(enu, abs=1e-12)
    assert k.body_rate_radps == pytest.approx((y[10], -y[11], -y[12]), abs=1e-15)
    assert k.bank_deg == pytest.approx(math.degrees(rigid_body_oracle.oracle_state(y)[3]))


def test_the_specific_force_is_the_loads_acceleration_less_gravity():
    # in a turn with its swing, against W's ground velocity differenced in time
    inputs = OpeningInputs()
    stepper, _ = fly_stepper(inputs, schedule=((0.0, 0.2, 1.0),), duration_s=3.0)
    h = 1e-3
    before = stepper.kinematics.at(stepper.sample())
    middle = stepper.kinematics.at(stepper.advance_to(stepper.time_s + h))
    after = stepper.kinematics.at(stepper.advance_to(stepper.time_s + h))
    accel_enu = (np.array(after.ground_velocity_enu_mps) - before.ground_velocity_enu_mps) / (
        2 * h
    )
    expected = np.array(middle.body_axes) @ (accel_enu + np.array([0.0, 0.0, G]))
    assert np.array(middle.specific_force_mps2) == pytest.approx(expected, abs=1e-4)
    assert np.linalg.norm(middle.specific_force_mps2) != pytest.approx(G, abs=0.05)  # swinging


def test_a_rigid_body_flight_lands_its_load_on_the_ground():
    inputs = OpeningInputs(deploy_altitude_m=120.0)
    flight = Flight(inputs, descent_model='rigid_body')
    t, tick = 0.0, 0
    while not flight.plant.landed:
        t += 0.5
        step = flight.step(t, tick)
        tick += 1
    assert step.truth.altitude_m == pytest.approx(inputs.ground_altitude_m, abs=1e-6)
    assert isinstance(step.sample, RigidBodySample)
    summary = flight.landing(step.sample)
    assert summary.time_s == step.sample.time_s


def test_through_a_wind_gradient_newtons_law_holds_in_the_ground_frame():
    # Without apparent mass the body is its rigid mass alone: m a_ground = F_aero + m g, the
    # acceleration differenced from O's ground velocity (R v_a + w(h)), the force the
    # oracle's own, so the shear term is checked without restating it.
    inputs = OpeningInputs(apparent_mass=0.0)
    profile = WindProfile((0.0, 300.0, 600.0), (0.0, 12.0, -4.0), (2.0, -6.0, 5.0))
    guided = GuidedInputs(wind_profile=profile)
    stepper, _ = fly_stepper(inputs, guided, schedule=((0.0, 0.1, 0.9),), duration_s=20.0)
    body = rigid_body_oracle.Body({'apparent_mass': 0.0})
    h = 1e-3

    def ground_velocity(y):
        rot = rigid_body_oracle.quaternion_matrix(y[3:7])
        east = np.interp(y[2], profile.altitudes_m, profile.east_mps)
        north = np.interp(y[2], profile.altitudes_m, profile.north_mps)
        return rot @ y[7:10] + np.array([north, east, 0.0])

    y0 = np.array(stepper.sample().body_state)
    y1 = np.array(stepper.advance_to(stepper.time_s + h).body_state)
    y2 = np.array(stepper.advance_to(stepper.time_s + h).body_state)
    assert 300.0 < y1[2] < 600.0  # in the gradient
    accel = (ground_velocity(y2) - ground_velocity(y0)) / (2 * h)
    x1 = rigid_body_oracle.oracle_state(y1)
    force, _ = body.loads(x1, density(y1[2]), 0.1, 0.9)
    rot = rigid_body_oracle.euler_matrix(*x1[3:6])
    expected = rot @ force / body.mass + np.array([0.0, 0.0, G])
    assert accel == pytest.approx(expected, abs=1e-4)
    gradient = np.hypot(-16.0, 11.0) / 300.0  # |dw/dh| between the rows at 300 and 600 m
    shear = gradient * abs(y2[2] - y0[2]) / (2 * h)
    assert shear > 1e-2  # the air's acceleration: a hundred times the tolerance


def test_the_loads_ground_velocity_is_the_rate_of_its_position_and_the_risers_hold_it():
    inputs = OpeningInputs()
    guided = GuidedInputs(wind_east_mps=3.0, wind_north_mps=1.0)
    stepper, _ = fly_stepper(inputs, guided, schedule=((0.0, 0.0, 0.8),), duration_s=4.0)
    h = 1e-3
    before = stepper.kinematics.at(stepper.sample())
    sample = stepper.advance_to(stepper.time_s + h)
    middle = stepper.kinematics.at(sample)
    after = stepper.kinematics.at(stepper.advance_to(stepper.time_s + h))
    rate = [
        (after.east_m - before.east_m) / (2 * h),
        (after.north_m - before.north_m) / (2 * h),
        (after.altitude_m - before.altitude_m) / (2 * h),
    ]
    assert middle.ground_velocity_enu_mps == pytest.approx(rate, abs=1e-5)
    # the risers: m_w (a_W - g) less the load's own drag (the oracle's), in body axes
    y = np.array(sample.body_state)
    body = rigid_body_oracle.Body({})
    v_w = y[7:10] + np.cross(y[10:13], body.W)
    drag = -0.5 * density(y[2]) * body.load_drag_area * np.linalg.norm(v_w) * v_w
    frd = np.array(middle.specific_force_mps2) * np.array([1.0, -1.0, -1.0])
    riser = sample.truth[TRUTH_RISER_FORCE]
    assert riser == pytest.approx(body.load_mass * frd - drag, rel=1e-12)
    assert sample.opening_force_n == pytest.approx(np.linalg.norm(riser), rel=1e-12)


# --- The trim (model/rigid_trim.py) ------------------------------------------------------


def test_the_trim_is_where_the_oracle_settles():
    # fsolve of the steady glide against the oracle's body, flown 90 s from off the trim:
    # the angles hold at any mass, area and altitude, the speed goes as sqrt(loading / rho)
    inputs = OpeningInputs()
    trim = rigid_trim(inputs, altitude_m=1000.0)
    x0 = np.zeros(12)
    x0[2], x0[6], x0[8] = -2000.0, 7.0, 2.0
    _, x, _, _ = rigid_body_oracle.fly(inputs.as_dict(), x0, 0.0, 90.0)
    # to 3e-4 rad (0.02 deg): a body sinking into denser air is slowed, never quite steady
    assert x[4] == pytest.approx(trim.pitch_rad, abs=3e-4)
    assert math.atan2(x[8], x[6]) == pytest.approx(trim.angle_of_attack_rad, abs=3e-4)
    rho_ratio = density(-x[2]) / density(1000.0)
    assert np.linalg.norm(x[6:9]) * math.sqrt(rho_ratio) == pytest.approx(
        trim.airspeed_mps, rel=1e-4
    )
    smaller = rigid_trim(OpeningInputs(load_mass_kg=100.0, canopy_area_m2=40.0), 5000.0)
    assert smaller.path_angle_rad == pytest.approx(trim.path_angle_rad, abs=1e-9)


# --- The attitude: a unit quaternion, singularity-free (issue 26, continued) ---------------


def test_a_constant_pitch_rate_loops_the_body_by_omega_t(engine):
    # Aerodynamics, gravity and apparent mass off, the body spun about its y axis (a principal
    # axis: Ixy = Iyz = 0): the rate stays constant and the attitude is R0 Ry(q t) in closed
    # form, through 90 deg of pitch (where Z-Y-X Euler rates are singular) and over the top.
    c = _stripped(gravity=False)._replace(apparent_per_density=np.zeros((6, 6)))
    g = GuidedInputs().constants(OpeningInputs())
    rate, duration = 0.9, 10.0  # 9 rad: past a full loop
    start = rigid_body_oracle.quaternion_of_euler(0.3, 0.2, -1.1)
    y = np.array([0.0, 0.0, 500.0, *start, 6.0, -1.0, 2.0, 0.0, rate, 0.0, 0.0])
    t, norms, turned = 0.0, [], []
    while t < duration:
        t, y, _, _ = engine.rigid_advance(t, y, False, t + 0.5, 0.01, c, g, 0.0, 0.0)
        norms.append(np.linalg.norm(y[3:7]))
        c_t, s_t = math.cos(rate * t), math.sin(rate * t)
        expected = rigid_body_oracle.quaternion_matrix(start) @ np.array(
            [[c_t, 0.0, s_t], [0.0, 1.0, 0.0], [-s_t, 0.0, c_t]]
        )
        turned.append(np.max(np.abs(rigid_body_oracle.quaternion_matrix(y[3:7]) - expected)))
    assert max(turned) < 1e-8  # RK4's truncation over 1000 steps of 0.009 rad
    assert np.max(np.abs(np.array(norms) - 1.0)) < 1e-15
    assert y[10:13] == pytest.approx((0.0, rate, 0.0), abs=1e-12)  # the rate held


def test_the_fast_deployment_of_the_issue_loops_and_lands_finite():
    # 295 m/s straight down at 20 km, a 7 kg load under 1.5 m^2, full right brake: the body
    # starts level at full opening with the air coming from below and turns over. With
    # Euler angles and whole 20 ms steps the state was not finite one tick after t_f2.
    inputs = OpeningInputs(
        aspect_ratio=2.6154, line_length_ratio=0.5676, payload_drag_area_ratio=0.4275,
        deploy_speed_mps=294.5787, deploy_angle_deg=90.0, apparent_mass=0.0,
        canopy_area_m2=1.5334, load_mass_kg=6.9119, deploy_altitude_m=20000.0,
    )  # fmt: skip
    flight = Flight(inputs, descent_model='rigid_body')
    flight.plant.set_command(0.0, 1.0)
    upside_down, t, tick = False, 0.0, 0
    while not flight.plant.landed:
        t += 0.01 if t < inputs.t_f2_s + 1.0 else 20.0
        step = flight.step(t, tick)  # raises FloatingPointError on a state not finite
        tick += 1
        if isinstance(step.sample, RigidBodySample):
            upside_down = upside_down or step.sample.rotation[8] < 0.0  # body z up
    assert upside_down  # it did turn over
    assert step.truth.altitude_m == pytest.approx(inputs.ground_altitude_m, abs=1e-6)
    assert all(math.isfinite(x) for x in step.sample.body_state)
