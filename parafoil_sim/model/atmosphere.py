"""The 1976 U.S. Standard Atmosphere up to 20 km, and standard gravity.

Works on floats and on numpy arrays alike. Above 20 km the isothermal layer is continued and
below sea level the troposphere law is continued; the model's inputs keep the deployment
altitude within [0, 20 000] m.
"""

import math

import numpy as np

G0_MPS2 = 9.80665
R_AIR_JPKGK = 287.05287
T0_K = 288.15
P0_PA = 101325.0
LAPSE_KPM = 0.0065
TROPOPAUSE_M = 11000.0
T_TROPOPAUSE_K = T0_K - LAPSE_KPM * TROPOPAUSE_M
_EXPONENT = G0_MPS2 / (R_AIR_JPKGK * LAPSE_KPM)
P_TROPOPAUSE_PA = P0_PA * (T_TROPOPAUSE_K / T0_K) ** _EXPONENT
_SCALE_HEIGHT_M = R_AIR_JPKGK * T_TROPOPAUSE_K / G0_MPS2


def temperature_k(altitude_m):
    """Air temperature, K, at altitude ``altitude_m`` (float or array).

    As in the spec, ``h`` enters the 1976 layer laws directly, so it acts as geopotential
    altitude.
    """
    h = np.asarray(altitude_m, dtype=float)
    return np.where(h < TROPOPAUSE_M, T0_K - LAPSE_KPM * h, T_TROPOPAUSE_K)


def pressure_at_pa(altitude_m):
    """Static pressure, Pa, at one altitude (float): :func:`pressure_pa`'s law, compiled too."""
    if altitude_m < TROPOPAUSE_M:
        ratio = max(T0_K - LAPSE_KPM * altitude_m, 1.0) / T0_K
        return P0_PA * ratio**_EXPONENT
    return P_TROPOPAUSE_PA * math.exp(-(altitude_m - TROPOPAUSE_M) / _SCALE_HEIGHT_M)


def pressure_pa(altitude_m):
    """Static pressure, Pa, at ``altitude_m`` (float in, float out; array in, array out)."""
    if isinstance(altitude_m, float | int):  # the node's path: numpy costs 20 us per call
        return pressure_at_pa(altitude_m)
    h = np.asarray(altitude_m, dtype=float)
    troposphere = P0_PA * (np.maximum(T0_K - LAPSE_KPM * h, 1.0) / T0_K) ** _EXPONENT
    stratosphere = P_TROPOPAUSE_PA * np.exp(-(h - TROPOPAUSE_M) / _SCALE_HEIGHT_M)
    return np.where(h < TROPOPAUSE_M, troposphere, stratosphere)


def pressure_altitude_m(pressure_pa_: float) -> float:
    """The altitude, m, at which the standard atmosphere has static pressure ``pressure_pa_``.

    :func:`pressure_pa` inverted layer by layer: what a barometric altimeter set to the
    standard sea-level pressure reads.
    """
    if pressure_pa_ >= P_TROPOPAUSE_PA:
        return (T0_K / LAPSE_KPM) * (1.0 - (pressure_pa_ / P0_PA) ** (1.0 / _EXPONENT))
    return TROPOPAUSE_M + _SCALE_HEIGHT_M * math.log(P_TROPOPAUSE_PA / pressure_pa_)


RHO0_KGPM3 = P0_PA / (R_AIR_JPKGK * T0_K)
RHO_TROPOPAUSE_KGPM3 = P_TROPOPAUSE_PA / (R_AIR_JPKGK * T_TROPOPAUSE_K)
#: The troposphere is rho = RHO0 (1 - h / TROPOSPHERE_TOP_M)^TROPOSPHERE_DENSITY_EXPONENT.
TROPOSPHERE_TOP_M = T0_K / LAPSE_KPM  # where the troposphere law would reach 0 K
TROPOSPHERE_DENSITY_EXPONENT = _EXPONENT - 1.0


def density_at_kgpm3(altitude_m):
    """Air density, kg/m^3, at one altitude (float): the law every engine evaluates.

    rho = p / (R T), written per layer so that the troposphere costs one power:
    rho = rho_0 (T / T_0)^(g / (R L) - 1) below 11 km, rho_11 exp(-(h - 11 km) / H) above.
    The power is taken as exp(e log1p(-h / h_top)), equal to a few ulp and faster than the
    general power (the engines spend most of their time here).
    """
    if altitude_m < TROPOPAUSE_M:
        log_ratio = math.log1p(-altitude_m / TROPOSPHERE_TOP_M)
        return RHO0_KGPM3 * math.exp(TROPOSPHERE_DENSITY_EXPONENT * log_ratio)
    return RHO_TROPOPAUSE_KGPM3 * math.exp(-(altitude_m - TROPOPAUSE_M) / _SCALE_HEIGHT_M)


#: Largest relative step (dh / (h_top - h) below 11 km, dh / H above) that
#: :func:`density_near_kgpm3` takes by its series: there the first term left out is below
#: 1e-16 of the density (0.084 s^5 and s^5 / 120), less than the rounding of the law itself.
DENSITY_SERIES_LIMIT = 1e-3
_E = TROPOSPHERE_DENSITY_EXPONENT
#: Coefficients of (1 - s)^e = 1 - e s (1 - (e - 1) s / 2 (1 - (e - 2) s / 3 (1 - ...))).
_C1, _C2, _C3, _C4 = _E, (_E - 1.0) / 2.0, (_E - 2.0) / 3.0, (_E - 3.0) / 4.0


def density_near_kgpm3(altitude_m, density_kgpm3_at, step_m):
    """Air density at ``altitude_m + step_m``, kg/m^3, from the density at ``altitude_m``.

    The same layer laws as :func:`density_at_kgpm3`, taken relative to a nearby altitude whose
    density is known, so that an integrator's step costs one evaluation of the law instead of
    four: in the troposphere rho(h + dh) / rho(h) = (1 - s)^e with s = dh / (h_top - h), in the
    stratosphere exp(-x) with x = dh / H, each summed to its fourth power in Horner form. For
    |s|, |x| <= :data:`DENSITY_SERIES_LIMIT` the sum equals the law to rounding (the tests
    hold it to 1e-15 of :func:`density_at_kgpm3`, a few ulp); a longer step, or one that crosses
    11 km, evaluates the law itself.
    """
    end_m = altitude_m + step_m
    if altitude_m < TROPOPAUSE_M and end_m < TROPOPAUSE_M:
        s = step_m / (TROPOSPHERE_TOP_M - altitude_m)
        if abs(s) <= DENSITY_SERIES_LIMIT:
            ratio = 1.0 - _C1 * s * (1.0 - _C2 * s * (1.0 - _C3 * s * (1.0 - _C4 * s)))
            return density_kgpm3_at * ratio
    elif altitude_m >= TROPOPAUSE_M and end_m >= TROPOPAUSE_M:
        x = step_m / _SCALE_HEIGHT_M
        if abs(x) <= DENSITY_SERIES_LIMIT:
            ratio = 1.0 - x * (1.0 - x / 2.0 * (1.0 - x / 3.0 * (1.0 - x / 4.0)))
            return density_kgpm3_at * ratio
    return density_at_kgpm3(end_m)


def density_kgpm3(altitude_m):
    """Air density, kg/m^3, at ``altitude_m`` (float in, float out; array in, array out).

    Floats go through :func:`density_at_kgpm3`; arrays through the same two layer laws
    written with numpy (the tests hold the two to 1e-14).
    """
    if isinstance(altitude_m, float | int):
        return density_at_kgpm3(float(altitude_m))
    h = np.asarray(altitude_m, dtype=float)
    ratio = np.maximum(1.0 - h / TROPOSPHERE_TOP_M, 0.0)
    troposphere = RHO0_KGPM3 * ratio**TROPOSPHERE_DENSITY_EXPONENT
    if h.size and np.max(h) < TROPOPAUSE_M:
        return troposphere
    stratosphere = RHO_TROPOPAUSE_KGPM3 * np.exp(-(h - TROPOPAUSE_M) / _SCALE_HEIGHT_M)
    return np.where(h < TROPOPAUSE_M, troposphere, stratosphere)
