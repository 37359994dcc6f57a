"""The telemetry core without ROS: specific force, body rate, pressure, fix, wind, noise, health.

Oracles that share no code with parafoil_sim/sensors/: the model's own equations of
motion (dynamics.slopes: drag and lift are what they take out of dv/dt and dtheta/dt),
finite differences of the stepper's path angle, the 1976 Standard Atmosphere table, the exact
WGS 84 geodetic-to-ECEF transformation, and numpy's Philox generator built afresh.
"""

import math

import numpy as np
import pytest
from sensor_oracles import CLAIMED_FIX_ERROR_M, drag_lift_over_mass, enu_m

from parafoil_sim.model.atmosphere import G0_MPS2, pressure_pa
from parafoil_sim.model.dynamics import Stage
from parafoil_sim.model.parameters import InputError, OpeningInputs
from parafoil_sim.model.stepper import OpeningStepper
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.health import drop_status, Level
from parafoil_sim.sensors.noise import SensorNoise
from parafoil_sim.sensors.settings import TELEMETRY_SPECS, TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

INPUTS = OpeningInputs()
# Times in each stage of the validation drop (t_f1 = 1.093 s, t_f2 = 1.486 s), the peak
# (0.364 s), and the glide.
TIMES_S = (0.0, 0.05, 0.2, 0.364, 0.8, 1.0929, 1.1, 1.3, 1.48, 1.5, 3.0, 8.0)


def states(times=TIMES_S, inputs=INPUTS, step_s=1e-3):
    stepper = OpeningStepper(inputs, step_s=step_s)
    return [stepper.advance_to(t) for t in times]


@pytest.mark.parametrize('inputs', [INPUTS, INPUTS.replace(parafoil_mass_kg=30.0)])
def test_specific_force_is_the_aerodynamic_force_over_the_mass(inputs):
    telemetry = Telemetry(inputs)
    for state in states(inputs=inputs):
        sample = telemetry.sample(state)
        drag, lift = drag_lift_over_mass(state, inputs)
        assert sample.specific_force_mps2 == pytest.approx(math.hypot(drag, lift), rel=1e-9)
        assert sample.specific_force_x_mps2 == pytest.approx(-drag, rel=1e-9)  # against v
        assert sample.specific_force_z_mps2 == pytest.approx(lift, rel=1e-9, abs=1e-12)
        # riser force: the load's share m_w of the same specific force
        assert sample.riser_force_x_n == pytest.approx(inputs.load_mass_kg * -drag, rel=1e-9)
        assert sample.riser_force_n == pytest.approx(
            inputs.load_mass_kg * sample.specific_force_mps2, rel=1e-12
        )
        # the path acceleration of the stepper is what the specific force and gravity give
        assert state.acceleration_mps2 == pytest.approx(
            sample.specific_force_x_mps2 + G0_MPS2 * math.sin(state.path_angle_rad), abs=1e-9
        )


def test_no_lift_during_initial_inflation_and_opening_force_identity():
    """F_k^2 - (m_w |f|)^2 = (m_w g cos theta)^2 while the canopy has no lift."""
    session = DropSession(DropSettings(update_rate_hz=1000.0), 0.0, 0)
    m_w = INPUTS.load_mass_kg
    checked = 0
    for i in range(2000):
        tick = session.tick(i * 1e-3)
        if tick.sample.stage is not Stage.INITIAL_INFLATION:
            continue
        f = tick.telemetry.specific_force_mps2
        lhs = tick.sample.opening_force_n**2 - (m_w * f) ** 2
        rhs = (m_w * G0_MPS2 * math.cos(tick.sample.path_angle_rad)) ** 2
        assert lhs == pytest.approx(rhs, rel=1e-6)
        assert tick.telemetry.lift_n == 0.0
        checked += 1
    assert checked > 1000


def test_steady_glide_specific_force_tends_to_g():
    (state,) = states((40.0,))
    sample = Telemetry(INPUTS).sample(state)
    assert sample.specific_force_mps2 == pytest.approx(G0_MPS2, rel=1e-3)
    assert abs(sample.body_rate_y_radps) < 1e-4
    assert sample.riser_force_n == pytest.approx(INPUTS.load_mass_kg * G0_MPS2, rel=1e-3)


def test_body_rate_is_the_path_angle_rate():
    telemetry = Telemetry(INPUTS)
    h = 1e-4
    for t in (0.1, 0.364, 0.9, 1.2, 1.4, 2.5):  # away from the kinks
        before, at, after = states((t - h, t, t + h), step_s=1e-5)
        rate = (after.path_angle_rad - before.path_angle_rad) / (2 * h)
        assert telemetry.sample(at).body_rate_y_radps == pytest.approx(rate, rel=1e-5, abs=1e-7)


# U.S. Standard Atmosphere 1976: its layer-base pressures at geopotential altitude, Pa (the
# model enters h into the layer laws as geopotential altitude).
LAYER_BASE_PA = {0.0: 101325.0, 11000.0: 22632.06, 20000.0: 5474.889}
R_STAR, M0, G0 = 8.31432, 0.0289644, 9.80665  # the standard's defining constants


def hydrostatic_pa(h_m):
    """The standard's pressure by integrating dp/dH = -g0 M0 p / (R* T(H)) from sea level."""
    from scipy.integrate import solve_ivp

    def temperature(h):
        return 288.15 - 0.0065 * min(h, 11000.0)

    sol = solve_ivp(
        lambda h, p: -G0 * M0 * p / (R_STAR * temperature(h)),
        (0.0, h_m),
        [101325.0],
        rtol=1e-11,
        atol=1e-9,
    )
    return sol.y[0, -1]


@pytest.mark.parametrize('h_m', [0.0, 530.0, 2000.0, 5000.0, 11000.0, 15000.0, 20000.0])
def test_static_pressure_is_the_1976_atmosphere(h_m):
    expected = LAYER_BASE_PA.get(h_m)
    # 1e-5: the model's R = 287.05287 J/(kg K) is R*/M0 = 287.0531 rounded (8e-7), which the
    # exponent g0/(R L) = 5.26 carries into p; well under a Pa at sea level.
    if expected is not None:
        assert pressure_pa(h_m) == pytest.approx(expected, rel=1e-5)
    assert pressure_pa(h_m) == pytest.approx(hydrostatic_pa(h_m), rel=1e-5)
    assert pressure_pa(np.array([h_m]))[0] == pytest.approx(pressure_pa(h_m), rel=1e-14)


def test_static_pressure_at_the_state_altitude():
    telemetry = Telemetry(INPUTS.replace(deploy_altitude_m=11500.0))
    for state in states(inputs=telemetry.inputs):
        expected = float(pressure_pa(np.array([state.altitude_m]))[0])
        assert telemetry.sample(state).static_pressure_pa == pytest.approx(expected, rel=1e-12)


#: The Earth's Gaussian radius of curvature at 47 deg N (sqrt of the meridian and prime-vertical
#: radii, 6 367 km to 6 399 km from the equator to 69 deg N); only for the tangent plane's drop.
EARTH_RADIUS_M = 6.38e6


@pytest.mark.parametrize(
    'lat, lon, heading, wind_e, wind_n',
    [
        (47.397742, 8.545594, 0.0, 0.0, 0.0),
        (47.397742, 8.545594, 30.0, 6.0, -4.0),
        (-33.9, 151.2, 270.0, -12.0, 3.0),
        (69.0, -179.99, 135.0, 0.0, 15.0),
        # the worst case measured: 18.3 mm at the end of the window, 280 m out
        (
            69.0,
            8.5,
            240.0,
            14.0 * math.sin(math.radians(240.0)),
            14.0 * math.cos(math.radians(240.0)),
        ),
    ],
)
def test_fix_is_deploy_point_plus_track_and_wind_drift(lat, lon, heading, wind_e, wind_n):
    settings = TelemetrySettings(
        deploy_latitude_deg=lat,
        deploy_longitude_deg=lon,
        track_heading_deg=heading,
        wind_east_mps=wind_e,
        wind_north_mps=wind_n,
    )
    telemetry = Telemetry(INPUTS, settings)
    h0 = INPUTS.deploy_altitude_m
    psi = math.radians(heading)
    for state in states((0.0, 0.364, 2.0, 10.0, 11.4858)):
        sample = telemetry.sample(state)
        assert sample.altitude_m == state.altitude_m  # the model's altitude, no geoid
        east, north, up = enu_m(
            lat, lon, h0, sample.latitude_deg, sample.longitude_deg, sample.altitude_m
        )
        t, x = state.time_s, state.downrange_m
        expected_east = x * math.sin(psi) + wind_e * t
        expected_north = x * math.cos(psi) + wind_n * t
        error_m = math.hypot(east - expected_east, north - expected_north)
        assert error_m < CLAIMED_FIX_ERROR_M, (t, east, north, error_m)
        # the ellipsoid falls below the tangent plane by d^2 / (2 R): under 6 mm here
        drop_m = (expected_east**2 + expected_north**2) / (2.0 * EARTH_RADIUS_M)
        assert up == pytest.approx(state.altitude_m - h0 - drop_m, abs=1e-4)
        # the odometry's map frame is ENU (REP 103): x east, y north of the deploy point
        assert sample.map_x_m == pytest.approx(expected_east, abs=1e-9)
        assert sample.map_y_m == pytest.approx(expected_north, abs=1e-9)


def test_due_north_track_moves_latitude_only():
    telemetry = Telemetry(INPUTS, TelemetrySettings(track_heading_deg=0.0))
    samples = [telemetry.sample(s) for s in states()]
    assert all(s.longitude_deg == telemetry.settings.deploy_longitude_deg for s in samples)
    latitudes = [s.latitude_deg for s in samples]
    assert latitudes == sorted(latitudes) and latitudes[-1] > latitudes[0]


def test_wind_moves_the_ground_position_and_changes_no_force():
    calm = Telemetry(INPUTS)
    windy = Telemetry(INPUTS, TelemetrySettings(wind_east_mps=8.0, wind_north_mps=-3.0))
    for state in states():
        a, b = calm.sample(state), windy.sample(state)
        for name in ('specific_force_x_mps2', 'specific_force_z_mps2', 'body_rate_y_radps'):
            assert getattr(a, name) == getattr(b, name)
        assert b.static_pressure_pa == a.static_pressure_pa
        assert (b.east_m - a.east_m, b.north_m - a.north_m) == pytest.approx(
            (8.0 * state.time_s, -3.0 * state.time_s)
        )
        # over ground in the parafoil frame: air velocity plus the wind, rotated by theta
        wind_map = np.array([-3.0, -8.0, 0.0])  # heading north: x north, y west
        theta = state.path_angle_rad
        air = state.velocity_mps * np.array([math.cos(theta), 0.0, -math.sin(theta)])
        ground = air + wind_map
        x_axis = np.array([math.cos(theta), 0.0, -math.sin(theta)])
        z_axis = np.array([math.sin(theta), 0.0, math.cos(theta)])
        assert b.ground_velocity_x_mps == pytest.approx(ground @ x_axis)
        assert b.ground_velocity_y_mps == pytest.approx(ground[1])
        assert b.ground_velocity_z_mps == pytest.approx(ground @ z_axis, abs=1e-12)


def noisy_session(seed=7, **values):
    settings = DropSettings.from_values(
        {'update_rate_hz': 1000.0, 'sensor_noise': True, 'noise_seed': seed, **values}
    )
    return DropSession(settings, 0.0, 0)


def run(session, ticks):
    return [session.tick(i / session.settings.update_rate_hz) for i in range(ticks)]


def test_noise_off_readings_are_the_truth():
    for tick in run(DropSession(DropSettings(update_rate_hz=1000.0), 0.0, 0), 1500):
        truth, read = tick.telemetry, tick.sensors
        assert read.accel_mps2 == (truth.specific_force_x_mps2, 0.0, truth.specific_force_z_mps2)
        assert read.gyro_radps == (0.0, truth.body_rate_y_radps, 0.0)
        assert read.static_pressure_pa == truth.static_pressure_pa
        assert (read.latitude_deg, read.longitude_deg, read.altitude_m) == (
            truth.latitude_deg,
            truth.longitude_deg,
            truth.altitude_m,
        )


def test_noise_has_the_standard_deviations_of_the_settings():
    session = noisy_session()
    ticks = run(session, 11_000)  # the validation drop at 1 kHz
    s = session.settings.telemetry
    truth = [t.telemetry for t in ticks]
    read = [t.sensors for t in ticks]
    accel = np.array([r.accel_mps2 for r in read]) - np.array(
        [(t.specific_force_x_mps2, 0.0, t.specific_force_z_mps2) for t in truth]
    )
    gyro = np.array([r.gyro_radps for r in read]) - np.array(
        [(0.0, t.body_rate_y_radps, 0.0) for t in truth]
    )
    pairs = list(zip(read, truth, strict=True))
    pressure = np.array([r.static_pressure_pa - t.static_pressure_pa for r, t in pairs])
    enu = np.array([enu_m(t.latitude_deg, t.longitude_deg, t.altitude_m,
                          r.latitude_deg, r.longitude_deg, r.altitude_m)
                    for r, t in pairs])  # fmt: skip
    for values, sigma in (
        (accel, s.imu_accel_noise_mps2),
        (gyro, s.imu_gyro_noise_radps),
        (pressure[:, None], s.pressure_noise_pa),
        (enu[:, :2], s.gnss_horizontal_noise_m),
        (enu[:, 2:], s.gnss_vertical_noise_m),
    ):
        for column in values.T:
            assert np.std(column) == pytest.approx(sigma, rel=0.10)
            assert abs(np.mean(column)) < 4 * sigma / math.sqrt(len(column))
    # white: no correlation between one tick and the next
    assert abs(np.corrcoef(accel[1:, 0], accel[:-1, 0])[0, 1]) < 0.05
    # truth never carries noise
    calm = run(DropSession(DropSettings(update_rate_hz=1000.0), 0.0, 0), 11_000)
    assert [t.telemetry for t in calm] == truth


def test_same_seed_same_ticks_same_noise_whatever_the_timing():
    a = run(noisy_session(seed=3), 500)
    b = run(noisy_session(seed=3), 500)
    assert [t.sensors for t in a] == [t.sensors for t in b]
    c = run(noisy_session(seed=4), 500)
    assert [t.sensors.accel_mps2 for t in a] != [t.sensors.accel_mps2 for t in c]
    # the noise of a tick is keyed by its index, not by when it ran: draw out of order
    noise = SensorNoise(3, Telemetry(INPUTS, TelemetrySettings(sensor_noise=True)).sigmas())
    forward = [noise.standard_normals(i).tolist() for i in range(20)]
    backward = [noise.standard_normals(i).tolist() for i in reversed(range(20))][::-1]
    assert forward == backward
    for i in (0, 19, 2**40):
        fresh = np.random.Generator(np.random.Philox(key=3, counter=i << 128))
        np.testing.assert_array_equal(noise.standard_normals(i), fresh.standard_normal(16))
        # the ten of the first telemetry come first: their noise is what it was
        first = np.random.Generator(np.random.Philox(key=3, counter=i << 128))
        np.testing.assert_array_equal(noise.standard_normals(i)[:10], first.standard_normal(10))


@pytest.mark.parametrize(
    'name, value',
    [
        ('deploy_latitude_deg', 90.0),
        ('deploy_latitude_deg', -91.0),
        ('deploy_longitude_deg', 180.5),
        ('track_heading_deg', 360.0),
        ('track_heading_deg', -1.0),
        ('wind_east_mps', math.nan),
        ('imu_accel_noise_mps2', -0.1),
        ('gnss_vertical_noise_m', math.inf),
        ('noise_seed', -1),
        ('noise_seed', 1.5),
        ('noise_seed', True),
        ('sensor_noise', 1),
    ],
)
def test_settings_refuse_bad_values_naming_them(name, value):
    with pytest.raises(InputError, match=name):
        TelemetrySettings(**{name: value})
    with pytest.raises(InputError, match=name):
        DropSettings.from_values({name: value})


def test_specs_have_the_contract_defaults():
    defaults = {s.name: s.default for s in TELEMETRY_SPECS}
    assert defaults['track_heading_deg'] == 0.0
    assert defaults['wind_east_mps'] == defaults['wind_north_mps'] == 0.0
    assert defaults['imu_accel_noise_mps2'] == 0.05
    assert defaults['imu_gyro_noise_radps'] == 0.005
    assert defaults['pressure_noise_pa'] == 10.0
    assert defaults['gnss_horizontal_noise_m'] == 2.5
    assert defaults['gnss_vertical_noise_m'] == 5.0
    assert TelemetrySettings().sensor_noise is False and TelemetrySettings().noise_seed == 0


def test_health_warns_under_95_percent_of_the_rate():
    def status_at(rate_hz):
        session = DropSession(DropSettings(update_rate_hz=100.0, glide_duration_s=100.0), 0.0, 0)
        n = int(2.0 * rate_hz)
        for i in range(n + 1):
            session.tick(i / rate_hz)
        return drop_status(session, 2.0, 3)

    good, slow = status_at(100.0), status_at(90.0)
    assert good.level is Level.OK and slow.level is Level.WARN
    values = dict(slow.values)
    assert float(values['achieved_rate_hz']) == pytest.approx(90.0, rel=0.02)
    assert values['drops_completed'] == '3'
    assert values['phase'] == 'gliding'
    assert float(values['simulated_time_s']) == pytest.approx(2.0)
    assert int(values['late_ticks']) == 0
    assert float(dict(good.values)['achieved_rate_hz']) == pytest.approx(100.0, rel=0.02)


def test_health_counts_late_ticks_and_is_ok_when_idle():
    session = DropSession(DropSettings(update_rate_hz=100.0), 0.0, 0)
    for wall in (0.0, 0.01, 0.02, 0.05, 0.06, 0.1):  # two gaps over 1.5 periods
        session.tick(wall)
    assert dict(drop_status(session, 0.1, 0).values)['late_ticks'] == '2'
    idle = drop_status(None, 5.0, 0)
    assert idle.level is Level.OK and dict(idle.values)['phase'] == 'idle'


def test_simulate_opening_csv_has_the_telemetry_columns(tmp_path):
    import csv

    from parafoil_sim.offline.simulate_opening import main
    from parafoil_sim.sensors.telemetry import TELEMETRY_COLUMNS

    path = tmp_path / 'drop.csv'
    assert main(['--csv', str(path)]) == 0
    rows = list(csv.DictReader(path.open()))
    assert set(TELEMETRY_COLUMNS) <= set(rows[0])
    m_w = INPUTS.load_mass_kg
    for row in rows[::50]:
        value = {k: float(v) for k, v in row.items() if v != ''}  # the body's columns: empty
        # the path acceleration in the same row is the specific force plus gravity along v
        along = value['specific_force_x_mps2'] + G0_MPS2 * math.sin(value['path_angle_rad'])
        assert along == pytest.approx(value['acceleration_mps2'], rel=1e-6, abs=1e-6)
        assert value['riser_force_x_n'] == pytest.approx(
            m_w * value['specific_force_x_mps2'], rel=1e-6
        )
        assert value['static_pressure_pa'] == pytest.approx(
            pressure_pa(value['altitude_m']), rel=1e-8
        )
