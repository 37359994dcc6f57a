"""The sensors at the load of the rigid body (rigid_body.md, "End, sensors and outputs").

Against an independent computation: the body's state is the plant's, everything read from it
is the oracle's (test/rigid_body_oracle.py, sharing no code with the package) and closed
form. The load W sits at ``r = (0, 0, 0.05319 b)`` below the centre of mass O; with the
oracle's rates of the state (``dv_a/dt``, ``domega/dt = alpha``) the load's acceleration in
body axes (constant wind: the air frame is inertial) is

    a_W = dv_a/dt + omega x v_a + alpha x r + omega x (omega x r)

and an accelerometer there reads ``a_W - R' g``, g down. The state is taken half a second
into a hard turn after a brake reversal, where the rotational terms are large.
"""

import math

import numpy as np
from oracle import density, pressure
import pytest
import rigid_body_oracle
from sensor_oracles import enu_m, field_enu

from parafoil_sim.model import OpeningInputs
from parafoil_sim.model.guided import GuidedInputs
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.rigid_stepper import RigidBodySample, RigidBodyStepper
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

G = 9.80665  # m/s^2, standard gravity
WIND_EAST, WIND_NORTH = 3.0, -1.5  # m/s
#: The small system the spec's ratios come from (a 1.9 m span: the fastest swing).
VALUES = {'load_mass_kg': 3.0, 'canopy_area_m2': 1.5, 'deploy_speed_mps': 15.0}
#: ENU from NED, and FLU from FRD (both their own inverse).
ENU_OF_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_OF_FRD = np.diag([1.0, -1.0, -1.0])


@pytest.fixture(scope='module')
def case():
    """The telemetry at one state in a hard turn, the state and the oracle's body."""
    inputs = OpeningInputs(**VALUES)
    settings = TelemetrySettings(wind_east_mps=WIND_EAST, wind_north_mps=WIND_NORTH)
    guided = settings.guided_inputs()
    stepper = RigidBodyStepper(inputs, guided)
    t2 = inputs.t_f2_s
    stepper.advance_to(t2 + 3.0)
    stepper.set_command(0.0, 1.0)
    stepper.advance_to(t2 + 6.0)
    stepper.set_command(1.0, 0.1)  # the reversal: the load swings out of the turn
    sample = stepper.advance_to(t2 + 6.5)
    assert isinstance(sample, RigidBodySample)
    telemetry = Telemetry(inputs, settings, guided, kinematics=stepper.kinematics)
    truth = telemetry.sample(sample)
    y = np.array(sample.body_state)
    x = rigid_body_oracle.oracle_state(y)  # the oracle's state: NED, Euler angles
    body = rigid_body_oracle.Body(VALUES)
    return telemetry, truth, telemetry.readings(truth, 0), x, body, settings


def test_the_accelerometer_reads_the_loads_acceleration_less_gravity(case):
    _, truth, readings, x, body, _ = case
    va, omega = x[6:9], x[9:12]
    rates = body.rhs(x, 1.0, 0.1)  # constant wind: the air-relative motion is still air's
    dva, alpha = rates[6:9], rates[9:12]
    r = body.W
    rotational = np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    a_w = dva + np.cross(omega, va) + rotational
    rot = rigid_body_oracle.euler_matrix(*x[3:6])
    f = FLU_OF_FRD @ (a_w - rot.T @ np.array([0.0, 0.0, G]))
    measured = (truth.specific_force_x_mps2, truth.specific_force_y_mps2)
    assert (*measured, truth.specific_force_z_mps2) == pytest.approx(f, abs=1e-6)
    assert readings.accel_mps2 == pytest.approx(f, abs=1e-6)  # no noise: the truth
    assert np.linalg.norm(rotational) > 1e-2  # the offset matters here, 1e4 times the tolerance
    assert abs(f[1]) > 1e-1  # a side force: the point mass never has one


def test_the_gyro_reads_the_body_rates_and_the_orientation_is_the_bodys(case):
    _, truth, readings, x, _, _ = case
    p, q, r = x[9:12]
    assert readings.gyro_radps == pytest.approx((p, -q, -r), abs=1e-15)  # FLU
    assert min(abs(p), abs(q), abs(r)) > 1e-2
    # the quaternion's matrix is the oracle's rotation, in ENU / FLU
    qx, qy, qz, qw = truth.orientation_xyzw
    matrix = np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )
    expected = ENU_OF_NED @ rigid_body_oracle.euler_matrix(*x[3:6]) @ FLU_OF_FRD
    assert matrix == pytest.approx(expected, abs=1e-12)


def test_the_risers_hold_the_load_against_its_own_drag(case):
    _, truth, _, x, body, _ = case
    rates = body.rhs(x, 1.0, 0.1)
    va, omega, r = x[6:9], x[9:12], body.W
    a_w = rates[6:9] + np.cross(omega, va) + np.cross(rates[9:12], r)
    a_w += np.cross(omega, np.cross(omega, r))
    rot = rigid_body_oracle.euler_matrix(*x[3:6])
    v_w = va + np.cross(omega, r)
    drag = -0.5 * density(-x[2]) * body.load_drag_area * np.linalg.norm(v_w) * v_w
    # Newton on the load alone: m_w a_W = m_w g + F_W + riser
    riser = body.load_mass * (a_w - rot.T @ np.array([0.0, 0.0, G])) - drag
    measured = (truth.riser_force_x_n, truth.riser_force_y_n, truth.riser_force_z_n)
    assert measured == pytest.approx(FLU_OF_FRD @ riser, abs=1e-5)
    assert truth.riser_force_n == pytest.approx(np.linalg.norm(riser), rel=1e-9)


def test_gnss_barometer_and_compass_are_at_the_load(case):
    telemetry, truth, readings, x, body, settings = case
    rot = rigid_body_oracle.euler_matrix(*x[3:6])
    w_ned = x[:3] + rot @ body.W
    lat0, lon0, h = settings.deploy_latitude_deg, settings.deploy_longitude_deg, -w_ned[2]
    east, north, _ = enu_m(lat0, lon0, h, readings.latitude_deg, readings.longitude_deg, h)
    # the fix to the exact WGS 84 transformation (docs/telemetry.md: under 2 cm this close)
    assert (east, north) == pytest.approx((w_ned[1], w_ned[0]), abs=0.02)
    assert readings.altitude_m == pytest.approx(-w_ned[2], abs=1e-9)
    assert truth.static_pressure_pa == pytest.approx(pressure(-w_ned[2]), rel=1e-9)
    # the fix's velocity: the load's over ground, R (v_a + omega x r) + wind
    v_w = rot @ (x[6:9] + np.cross(x[9:12], body.W)) + np.array([WIND_NORTH, WIND_EAST, 0.0])
    assert readings.velocity_enu_mps == pytest.approx(ENU_OF_NED @ v_w, abs=1e-9)
    # the compass: the field of the settings in body axes
    field = field_enu(
        settings.magnetic_declination_deg,
        settings.magnetic_inclination_deg,
        settings.magnetic_field_ut,
    )
    body_of_enu = (ENU_OF_NED @ rot @ FLU_OF_FRD).T
    assert readings.magnetic_field_ut == pytest.approx(body_of_enu @ field, abs=1e-9)
    assert np.linalg.norm(rot @ body.W) > 0.05  # the load is that far from O: it shows
    assert abs(w_ned[1] - x[1]) + abs(w_ned[0] - x[0]) > 1e-3  # banked: horizontally too


def test_the_odometry_is_the_centre_of_mass(case):
    _, truth, _, x, body, _ = case
    rot = rigid_body_oracle.euler_matrix(*x[3:6])
    assert truth.odometry_position_m == pytest.approx((x[1], x[0], -x[2]), abs=1e-12)
    wind_body = rot.T @ np.array([WIND_NORTH, WIND_EAST, 0.0])
    expected = FLU_OF_FRD @ (x[6:9] + wind_body)
    assert truth.odometry_velocity_mps == pytest.approx(expected, abs=1e-9)


def test_angle_of_attack_and_sideslip_are_at_the_canopy(case):
    _, truth, _, x, body, _ = case
    v_p = x[6:9] + np.cross(x[9:12], body.P)
    alpha = math.degrees(math.atan2(v_p[2], v_p[0]))
    beta = math.degrees(math.asin(v_p[1] / np.linalg.norm(v_p)))
    assert truth.angle_of_attack_deg == pytest.approx(alpha, abs=1e-9)
    assert truth.sideslip_deg == pytest.approx(beta, abs=1e-9)
    assert abs(beta) > 0.1  # a sideslip in the reversal


def test_the_point_mass_has_no_angle_and_its_odometry_is_its_point():
    inputs = OpeningInputs(**VALUES, deploy_altitude_m=900.0)
    guided = GuidedInputs(wind_east_mps=WIND_EAST)
    telemetry = Telemetry(inputs, TelemetrySettings(wind_east_mps=WIND_EAST), guided)
    stepper = GuidedStepper(inputs, guided)
    stepper.advance_to(inputs.t_f2_s + 2.0)
    stepper.set_command(0.0, 1.0)
    truth = telemetry.sample(stepper.advance_to(inputs.t_f2_s + 5.0))
    assert truth.angle_of_attack_deg is None and truth.sideslip_deg is None
    assert truth.odometry_position_m == (truth.east_m, truth.north_m, truth.altitude_m)
    velocity = (
        truth.ground_velocity_x_mps,
        truth.ground_velocity_y_mps,
        truth.ground_velocity_z_mps,
    )
    assert truth.odometry_velocity_mps == velocity
    assert truth.specific_force_y_mps2 == 0.0 and truth.riser_force_y_n == 0.0
    assert truth.body_rate_z_radps != 0.0  # turning
