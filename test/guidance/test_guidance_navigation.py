"""The navigation filter against an independent forward model of the sensors.

The body frame is built with scipy's rotations (the map turned by the heading, the path angle
and the bank, as docs/steering.md defines ``parafoil``), the field from declination and
inclination; the barometric height against the 1976 Standard Atmosphere's table.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from parafoil_sim.guidance.navigation import (
    compass_heading_rad,
    NavigationFilter,
    NavigationInputs,
    NavigationSettings,
)
from parafoil_sim.model.atmosphere import pressure_altitude_m
from parafoil_sim.model.geodesy import LocalTangentPlane

DECLINATION, INCLINATION, FIELD_T = math.radians(3.0), math.radians(63.5), 48e-6


def field_map():
    horizontal = FIELD_T * math.cos(INCLINATION)
    return np.array([
        horizontal * math.sin(DECLINATION),
        horizontal * math.cos(DECLINATION),
        -FIELD_T * math.sin(INCLINATION),
    ])  # fmt: skip


def field_body(heading, path_angle, bank):
    """The reading in ``parafoil``: map = Rz(pi/2 - psi) Ry(theta) Rx(phi) body."""
    rotation = Rotation.from_euler('ZYX', [math.pi / 2 - heading, path_angle, bank])
    return tuple(rotation.inv().apply(field_map()))


@pytest.mark.parametrize('heading_deg', [0.0, 45.0, 135.0, 200.0, 359.0])
@pytest.mark.parametrize('path_angle_deg,bank_deg', [(0.0, 0.0), (19.9, 0.0), (19.9, 15.0),
                                                     (25.0, -20.0)])  # fmt: skip
def test_compass_levels_the_reading(heading_deg, path_angle_deg, bank_deg):
    psi, theta, phi = (math.radians(a) for a in (heading_deg, path_angle_deg, bank_deg))
    reading = field_body(psi, theta, phi)
    hint = psi + math.radians(2.0)  # a course through the air 2 deg off
    heading, bank = compass_heading_rad(reading, theta, INCLINATION, DECLINATION, hint)
    assert math.degrees(heading) == pytest.approx(heading_deg % 360.0, abs=1e-9)
    assert math.degrees(bank) == pytest.approx(bank_deg, abs=1e-9)


def test_an_unlevelled_compass_would_be_far_off():
    """Why the levelling matters: the reading's own horizontal direction, at 63.5 deg
    inclination in a 19.9 deg glide with 15 deg of bank, is tens of degrees off."""
    psi, theta, phi = math.radians(90.0), math.radians(19.9), math.radians(15.0)
    bx, by, _ = field_body(psi, theta, phi)
    naive = math.degrees(math.atan2(by, bx) + DECLINATION)
    assert abs(naive - 90.0) > 20.0


@pytest.mark.parametrize('altitude_m,pressure_pa', [(0.0, 101325.0), (1000.0, 89874.6),
                                                    (5000.0, 54019.9), (11000.0, 22632.1),
                                                    (15000.0, 12044.6)])  # fmt: skip
def test_barometric_height_against_the_1976_table(altitude_m, pressure_pa):
    """U.S. Standard Atmosphere 1976, Table I (geopotential altitude), pressure to 6 digits."""
    assert pressure_altitude_m(pressure_pa) == pytest.approx(altitude_m, abs=0.1)


def test_filter_in_a_steady_turn():
    """A steady coordinated turn: the filter finds heading, position and height."""
    plane = LocalTangentPlane(47.4, 8.5)
    settings = NavigationSettings(47.4, 8.5, target_altitude_m=400.0,
                                  magnetic_declination_deg=3.0,
                                  magnetic_inclination_deg=63.5)  # fmt: skip
    nav_filter = NavigationFilter(settings)
    airspeed, sink, rate = 8.84, 3.2, math.radians(10.0)  # horizontal airspeed, 10 deg/s
    speed = math.hypot(airspeed, sink)
    bank = math.atan(speed * rate / 9.80665)
    theta = math.atan2(sink, airspeed)
    from parafoil_sim.model.atmosphere import pressure_pa

    for i in range(50):
        t = 0.1 * i
        psi = 1.0 + rate * t
        east, north, h = 100.0 + 10 * t, -50.0, 1000.0 - sink * t
        lat, lon = plane.geodetic_deg(east, north, h)
        readings = NavigationInputs(t, lat, lon, h, airspeed * math.sin(psi),
                                  airspeed * math.cos(psi), -sink, field_body(psi, theta, bank),
                                  float(pressure_pa(h)), 'gliding')  # fmt: skip
        nav_filter.set_air_estimate(airspeed, 0.0, 0.0)
        nav = nav_filter.update(readings)
    assert nav.heading_rad == pytest.approx(psi % (2 * math.pi), abs=1e-6)
    assert (nav.east_m, nav.north_m) == pytest.approx((east, north), abs=1e-6)
    assert nav.height_m == pytest.approx(h - 400.0, abs=1e-6)
    assert nav.gliding


@pytest.mark.parametrize('heading_deg', [0.0, 90.0, 150.0, 270.0])
def test_filter_levels_a_canopy_flying_at_its_trim_angle_of_attack(heading_deg):
    """The rigid body's nose is its angle of attack above the air path (17 deg down, 18.3 deg
    of angle of attack: 1.3 deg nose up): told its trim angle of attack, the filter reads the
    heading; levelled by the path angle alone (the point mass's body) it was 3 to 64 deg off
    at every heading but magnetic south, and read south for the headings around it (the
    rigid body's 959 m mean miss)."""
    plane = LocalTangentPlane(47.4, 8.5)
    airspeed, path, aoa = 7.1, math.radians(16.95), 18.3
    sink = airspeed * math.tan(path)
    psi = math.radians(heading_deg)
    from parafoil_sim.model.atmosphere import pressure_pa

    lat, lon = plane.geodetic_deg(0.0, 0.0, 500.0)
    readings = NavigationInputs(0.0, lat, lon, 500.0, airspeed * math.sin(psi),
                                airspeed * math.cos(psi), -sink,
                                field_body(psi, path - math.radians(aoa), 0.0),
                                float(pressure_pa(500.0)), 'gliding')  # fmt: skip
    errors = {}
    for told in (aoa, 0.0):
        settings = NavigationSettings(47.4, 8.5, magnetic_declination_deg=3.0,
                                      magnetic_inclination_deg=63.5,
                                      trim_angle_of_attack_deg=told)  # fmt: skip
        nav_filter = NavigationFilter(settings)
        nav_filter.set_air_estimate(airspeed, 0.0, 0.0)
        heading = nav_filter.update(readings).heading_rad
        errors[told] = abs(math.remainder(heading - psi, 2 * math.pi))
    assert errors[aoa] < 1e-6
    assert math.degrees(errors[0.0]) > 20.0
