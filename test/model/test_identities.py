"""Physical identities and published tables the model must satisfy; none copies the model.

Only the public API is used (``simulate_drop``, the ``DropResult`` attributes and summary
figures, the atmosphere functions), so these tests hold through a rewrite of the internals.
"""

from collections.abc import Mapping
import functools
import math

import numpy as np
import oracle
import pytest
from scipy.integrate import quad

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.atmosphere import (
    density_kgpm3,
    density_near_kgpm3,
    pressure_pa,
    temperature_k,
)

G = 9.80665  # m/s^2, standard gravity (3rd CGPM, 1901)


def summary_value(result, key):
    """A summary figure, whether the summary is a dict or a dataclass with these names."""
    s = result.summary
    return s[key] if isinstance(s, Mapping) else getattr(s, key)


# --- The atmosphere against the U.S. Standard Atmosphere 1976 ---------------------------
# U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335), values at geopotential
# altitude H, to the 5 significant figures of its tables; sea level and the layer bases
# (H = 0, 11 000 and 20 000 m) are its Table 4 (101 325, 22 632.06, 5 474.889 Pa). The
# tolerance is half a unit of the last printed digit, so the strings carry the precision.
US1976 = [
    # H m, T K, p Pa, rho kg/m^3
    (0.0, '288.15', '101325', '1.2250'),
    (1000.0, '281.65', '89875', '1.1116'),
    (2000.0, '275.15', '79495', '1.0065'),
    (5000.0, '255.65', '54020', '0.73612'),
    (10000.0, '223.15', '26436', '0.41271'),
    (11000.0, '216.65', '22632', '0.36392'),
    (15000.0, '216.65', '12045', '0.19367'),
    (20000.0, '216.65', '5474.9', '0.088035'),
]


def _half_unit(text):
    """Half a unit in the last digit of a printed number."""
    digits = len(text.split('.')[1]) if '.' in text else 0
    return 0.5 * 10.0**-digits


@pytest.mark.parametrize('h, t_text, p_text, rho_text', US1976)
def test_atmosphere_matches_the_1976_tables(h, t_text, p_text, rho_text):
    assert float(temperature_k(h)) == pytest.approx(float(t_text), abs=_half_unit(t_text))
    assert float(pressure_pa(h)) == pytest.approx(float(p_text), abs=_half_unit(p_text))
    assert float(density_kgpm3(h)) == pytest.approx(float(rho_text), abs=_half_unit(rho_text))
    # arrays give the same numbers as floats
    assert density_kgpm3(np.array([h, 1.0]))[0] == pytest.approx(density_kgpm3(h), rel=1e-14)


ALTITUDES_M = np.concatenate([np.linspace(0.0, 10990.0, 60), np.linspace(11010.0, 20000.0, 40)])


def test_ideal_gas_law():
    """p = rho R T with R = 287.05287 J/(kg K) (ICAO Doc 7488 value, the spec's)."""
    p = pressure_pa(ALTITUDES_M)
    rho = density_kgpm3(ALTITUDES_M)
    t = temperature_k(ALTITUDES_M)
    np.testing.assert_allclose(p / (rho * t), 287.05287, rtol=1e-12)
    scalar = [pressure_pa(h) / (density_kgpm3(float(h)) * temperature_k(h)) for h in ALTITUDES_M]
    np.testing.assert_allclose(scalar, 287.05287, rtol=1e-12)


def test_hydrostatic_balance():
    """dp/dh = -rho g, by central differences of the pressure (away from the 11 km kink).

    The truncation error of a +/-0.5 m difference is (0.5 m / H)^2 / 6 ~ 5e-10 for a scale
    height H of 6 km or more; round-off of p(h + 0.5) - p(h - 0.5) is ~1e-16 p / 1e-4 p.
    """
    dh = 0.5
    slope = (pressure_pa(ALTITUDES_M + dh) - pressure_pa(ALTITUDES_M - dh)) / (2 * dh)
    np.testing.assert_allclose(slope, -density_kgpm3(ALTITUDES_M) * G, rtol=1e-8)


def test_layers_meet_at_the_tropopause():
    below, above = np.nextafter(11000.0, 0.0), 11000.0
    for law in (temperature_k, pressure_pa, density_kgpm3):
        assert float(law(below)) == pytest.approx(float(law(above)), rel=1e-12)


# Steps of the fixed-step engines: the relative step dh / (h_top - h) (dh / H above 11 km)
# at the series limit 1e-3 and its sign, below it, and beyond it (the law itself is taken).
RELATIVE_STEPS = (1e-3, -1e-3, 0.999e-3, 3e-4, 1e-6, 2e-3, -0.05, 0.3)
#: Troposphere top (where the 1976 lapse would reach 0 K) and the stratosphere's scale
#: height, from the table constants: T0 / L and R T11 / g.
H_TOP_M = 288.15 / 0.0065
SCALE_HEIGHT_M = 287.05287 * 216.65 / G


@pytest.mark.parametrize('relative_step', RELATIVE_STEPS)
def test_density_near_an_altitude_is_the_ideal_gas_law(relative_step):
    """The density a step takes from its start equals p / (R T) at its end, to rounding.

    The oracle evaluates the 1976 pressure and temperature at h + dh (its own code); the
    tolerance is 2e-15, a few rounding errors of either side: a series short by one power
    is 3e-13 off at the limit, one taken beyond it 1e-6 or more.
    """
    h_m = np.concatenate([np.linspace(0.0, 10900.0, 41), np.linspace(11000.0, 19900.0, 31)])
    length_m = np.where(h_m < 11000.0, H_TOP_M - h_m, SCALE_HEIGHT_M)
    for h, length in zip(h_m, length_m, strict=True):
        dh = relative_step * length
        if (h < 11000.0) != (h + dh < 11000.0):
            continue  # across the tropopause: below
        near = density_near_kgpm3(float(h), density_kgpm3(float(h)), float(dh))
        assert near == pytest.approx(oracle.density(h + dh), rel=2e-15, abs=0.0), (h, dh)


def test_density_near_across_the_tropopause_is_the_law():
    for h, dh in ((10990.0, 20.0), (11010.0, -20.0), (10999.999, 0.002)):
        near = density_near_kgpm3(h, density_kgpm3(h), dh)
        assert near == pytest.approx(oracle.density(h + dh), rel=2e-15, abs=0.0)


# --- Energy: drag takes it, lift does no work, gravity trades it with height ---------------
ENERGY_CASES = {
    'validation': {},
    'table3-20-vertical': {
        'load_mass_kg': 2500.0,
        'canopy_area_m2': 325.0,
        'deploy_speed_mps': 65.0,
        'deploy_altitude_m': 3550.0,
        'deploy_angle_deg': 90.0,
    },
    'climbing-across-tropopause': {
        'deploy_altitude_m': 10900.0,
        'deploy_speed_mps': 150.0,
        'deploy_angle_deg': -60.0,
    },
    'heavy-parafoil-n3': {'parafoil_mass_kg': 150.0, 'inflation_exponent': 3.0},
    'lands': {'deploy_altitude_m': 30.0, 'deploy_angle_deg': 30.0},
}


@pytest.mark.parametrize('case', ENERGY_CASES)
def test_energy_balance_along_the_drop(case):
    """d/dt (v^2 / 2 + g h) = -D v / M, D = rho v^2 (CA)_D / 2, along the whole drop.

    Lift is normal to the path and does no work, so it is absent. The drag power is integrated
    (scipy quad) on the solver's dense output, with the drag area from the spec's inflation
    law and the density from the 1976 atmosphere, both as the oracle writes them.
    """
    values = ENERGY_CASES[case]
    result = simulate_drop(OpeningInputs(**values))
    drop = oracle.Drop(values)
    end = summary_value(result, 'final_time_s')
    bounds = [(0.0, drop.t_f1, oracle.INITIAL), (drop.t_f1, drop.t_f2, oracle.FILLING)]
    bounds.append((drop.t_f2, end, oracle.OPEN))

    def specific_energy(t):
        v, _, h, _ = result.state_at(t)
        return 0.5 * v * v + G * h

    def drag_power(t, stage):
        v, _, h, _ = result.state_at(t)
        drag_area = drop.areas(stage, t)[0]
        return 0.5 * oracle.density(h) * v**3 * drag_area / drop.m

    e0 = specific_energy(0.0)
    dissipated, worst, scale = 0.0, 0.0, 0.5 * drop.y0[0] ** 2 + G * abs(drop.y0[2])
    for t0, t1, stage in bounds:
        if t1 <= t0 or t0 >= end:
            continue
        edges = np.linspace(t0, min(t1, end), 40)
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            part, error = quad(drag_power, a, b, args=(stage,), epsabs=0.0, epsrel=1e-12)
            assert error < 1e-9 * scale
            dissipated += part
            worst = max(worst, abs(specific_energy(b) - e0 + dissipated))
    # the solver's floor (1e-7 of the scale, as in test_oracle.py); quad is far below it
    assert worst <= 1e-7 * scale
    assert dissipated > 0.01 * scale  # the check is not vacuous: drag took energy


# --- Steady glide -------------------------------------------------------------------------
def test_steady_glide_angle_and_speed():
    """Fully open, the aerodynamic force balances weight and the path angle is atan(D / L).

    With the spec's default areas (12.6 and 34.8 m^2 on 60 m^2), theta_s = atan(12.6 / 34.8)
    = 19.90 deg and q sqrt((CA)_D,s^2 + (CA)_L,s^2) = M g. The glide is quasi-steady: as it
    descends the density grows (scale height H = -rho / (drho/dh)), the equilibrium speed
    v ~ rho^(-1/2) falls at a = dv/dt = -v^2 sin(theta) / (2 H), and the balance along and
    across the path, (g sin(theta) - a) / (g cos(theta)) = tan(theta_s), puts the angle at
    theta_s + a cos(theta_s) / g (about -0.014 deg here). The terms left out are of relative
    order (time constant of the glide) / (time to descend one scale height), ~1e-3, so each
    check holds to 1 % of its quasi-steady correction.
    """
    inputs = OpeningInputs(deploy_altitude_m=5000.0)
    result = simulate_drop(inputs, glide_duration_s=120.0)
    assert not summary_value(result, 'landed')
    h, v = summary_value(result, 'final_altitude_m'), summary_value(result, 'final_speed_mps')
    theta_s = math.atan(12.6 / 34.8)
    rho = oracle.density(h)
    scale_height = -rho / (oracle.density(h + 0.5) - oracle.density(h - 0.5))
    a = -v * v * math.sin(theta_s) / (2 * scale_height)
    correction = a * math.cos(theta_s) / G
    angle = math.radians(summary_value(result, 'final_path_angle_deg'))
    assert angle == pytest.approx(theta_s + correction, abs=0.01 * abs(correction))
    theta = theta_s + correction
    aero_force_per_mass = math.hypot(G * math.sin(theta) - a, G * math.cos(theta))
    speed = math.sqrt(2 * 200.0 * aero_force_per_mass / (rho * math.hypot(12.6, 34.8)))
    still_air = math.sqrt(2 * 200.0 * G / (rho * math.hypot(12.6, 34.8)))
    assert v == pytest.approx(speed, abs=0.01 * abs(speed - still_air))


# --- Closed form of the spec's check 1 -------------------------------------------------------
@pytest.mark.parametrize('n', [0.5, 1.0, 2.0, 4.0])
def test_closed_form_without_gravity(no_gravity, n):
    """Check 1 of the spec: g = 0, (CA)_D,1 = 0, theta_k = 0, M = m_w; h and rho stay put.

    Then M dv/dt = -q (CA)_D,2 (t/t_f1)^n in the first stage. With u = 1/v:
    du/dt = c t^n, c = rho (CA)_D,2 / (2 M t_f1^n), so v = v_k / (1 + s) with
    s = c v_k t^(n+1) / (n+1); F = m_w |dv/dt| is largest at s = n / (n+2). Hence
    v_peak = v_k (n+2) / (2n+2), F_max t_peak = m_w v_k n (n+2) / (4 (n+1)) and
    t_peak = (n (n+1) / ((n+2) c v_k))^(1/(n+1)), with rho = 1.1116 kg/m^3 at 1000 m
    (1976 table).
    """
    m_w, v_k, area, lam = 200.0, 40.0, 60.0, 40.0  # a long first stage holds the peak
    inputs = OpeningInputs(
        load_mass_kg=m_w,
        canopy_area_m2=area,
        deploy_speed_mps=v_k,
        deploy_altitude_m=1000.0,  # a 1976 table altitude, clear of the ground
        deploy_angle_deg=0.0,
        drag_area_initial_ratio=1e-12,  # the bound is > 0; 1e-12 of A is zero to 1e-12
        lambda_initial=lam,
        inflation_exponent=n,
    )
    result = simulate_drop(inputs, glide_duration_s=0.0, engine=no_gravity)
    s = functools.partial(summary_value, result)
    t_f1 = lam * math.sqrt(4 * area / math.pi) / v_k
    drag_area_spread = 48.0 / 60.0 * area  # (CA)_D,2 by the spec's default ratio
    c = 1.1116 * drag_area_spread / (2 * m_w * t_f1**n)
    t_peak = (n * (n + 1) / ((n + 2) * c * v_k)) ** (1 / (n + 1))
    assert str(getattr(s('peak_stage'), 'name', s('peak_stage'))).lower() == 'initial_inflation'
    assert s('velocity_at_peak_mps') == pytest.approx(v_k * (n + 2) / (2 * n + 2), rel=1e-6)
    product = m_w * v_k * n * (n + 2) / (4 * (n + 1))
    assert s('peak_force_n') * s('peak_time_s') == pytest.approx(product, rel=1e-6)
    # the table's 1.1116 is good to half a unit, 4.5e-5 of it, so t_peak to 4.5e-5 / (n + 1)
    assert s('peak_time_s') == pytest.approx(t_peak, rel=4.5e-5 / (n + 1))
