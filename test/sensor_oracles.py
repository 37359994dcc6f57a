"""Oracles the sensor tests share (no tests in here), none of them parafoil_sim's own code.

The exact WGS 84 geodetic-to-ECEF transformation, the geomagnetic field in ENU written from its
definitions, and the drag and lift per unit mass taken out of the model's equations of motion
(``dynamics.slopes``: they are what it takes out of dv/dt and dtheta/dt).
"""

import math

import numpy as np

from parafoil_sim.model.atmosphere import G0_MPS2
from parafoil_sim.model.dynamics import DropConstants, path_rates, slopes
from parafoil_sim.model.parameters import OpeningInputs

#: The validation drop, the default inputs.
VALIDATION_INPUTS = OpeningInputs()

A_M, F = 6378137.0, 1.0 / 298.257223563  # WGS 84, from its definition


def ecef_m(lat_deg, lon_deg, h_m):
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    e2 = F * (2.0 - F)
    n = A_M / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
    return np.array(
        [
            (n + h_m) * math.cos(lat) * math.cos(lon),
            (n + h_m) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - e2) + h_m) * math.sin(lat),
        ]
    )


def enu_m(lat0, lon0, h0, lat, lon, h):
    """Exact east, north, up of a point from an origin, through ECEF."""
    d = ecef_m(lat, lon, h) - ecef_m(lat0, lon0, h0)
    p, q = math.radians(lat0), math.radians(lon0)
    east = np.array([-math.sin(q), math.cos(q), 0.0])
    north = np.array([-math.sin(p) * math.cos(q), -math.sin(p) * math.sin(q), math.cos(p)])
    up = np.array([math.cos(p) * math.cos(q), math.cos(p) * math.sin(q), math.sin(p)])
    return d @ east, d @ north, d @ up


#: The accuracy docs/telemetry.md claims for the local east-north-up fix against the exact
#: WGS 84 transformation within 300 m of the deploy point ("under 2 cm"; the error grows as
#: the square of the distance: 18.3 mm at 69 deg N, 280 m out, the worst case of
#: sensors/test_telemetry.py).
CLAIMED_FIX_ERROR_M = 0.02


def drag_lift_over_mass(state, inputs=VALIDATION_INPUTS):
    """D / M and L / M taken out of the model's equations of motion at one state."""
    c = DropConstants.from_inputs(inputs)
    v, theta = state.velocity_mps, state.path_angle_rad
    u, w = v * math.cos(theta), v * math.sin(theta)
    du, dw, _, _ = slopes(state.stage, state.time_s, u, w, state.altitude_m, c)
    _, dv, dtheta = path_rates(u, w, du, dw)
    return G0_MPS2 * math.sin(theta) - dv, G0_MPS2 * math.cos(theta) - v * dtheta


def field_enu(declination_deg, inclination_deg, field_ut):
    """The field in ENU, written from the definitions: north, east, down components."""
    d, i = math.radians(declination_deg), math.radians(inclination_deg)
    north = field_ut * math.cos(i) * math.cos(d)
    east = field_ut * math.cos(i) * math.sin(d)
    down = field_ut * math.sin(i)
    return np.array([east, north, -down])
