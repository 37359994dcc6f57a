# ruff: noqa: E501  (snippets are exact source lines)
"""The mutants of `make mutate`: one textual change each to a copy of parafoil_sim.

Each row is (name, file under parafoil_sim/, exact source snippet, replacement, what it
breaks, and why it is equivalent if it is expected to survive). The snippet must occur
exactly once in the file; when the code has moved, run_mutants.py stops with
'snippet not found' naming the row, so that the row can be retargeted rather than silently
skipped. Retargeted to the model written once (dynamics.py, kernels.py; commit f1247bc).

The compiled engines are built from the same functions, so a row in atmosphere.py,
dynamics.py or kernels.py reaches the solver, the stepper and the batch alike; the runner
gives every mutant a fresh numba cache (see run_mutants.py), so no engine runs machine code
compiled from the unmutated sources.
"""

from typing import NamedTuple, Optional


class Mutant(NamedTuple):
    name: str
    file: str
    snippet: str
    replacement: str
    breaks: str
    equivalent: Optional[str] = None


def _m(name, file, snippet, replacement, breaks, equivalent=None):
    return Mutant(name, file, snippet, replacement, breaks, equivalent)


ATM = 'model/atmosphere.py'
DYN = 'model/dynamics.py'
KER = 'model/kernels.py'
SPE = 'model/input_specs.py'
SOL = 'model/solver.py'
STE = 'model/stepper.py'
BAT = 'model/batch.py'

MUTANTS = (
    # --- atmosphere: constants and layer laws (every engine evaluates density_at_kgpm3) ----
    _m(
        'stratosphere-scale-height-sea-level-T',
        ATM,
        '_SCALE_HEIGHT_M = R_AIR_JPKGK * T_TROPOPAUSE_K / G0_MPS2',
        '_SCALE_HEIGHT_M = R_AIR_JPKGK * T0_K / G0_MPS2',
        'isothermal layer: scale height from 288.15 K instead of 216.65 K (issue 13)',
    ),
    _m(
        'troposphere-density-pressure-exponent',
        ATM,
        'TROPOSPHERE_DENSITY_EXPONENT = _EXPONENT - 1.0',
        'TROPOSPHERE_DENSITY_EXPONENT = _EXPONENT',
        'troposphere density with the pressure exponent g/(R L), not g/(R L) - 1 (issue 13)',
    ),
    _m(
        'lapse-rate',
        ATM,
        'LAPSE_KPM = 0.0065',
        'LAPSE_KPM = 0.0060',
        'troposphere lapse rate 6.0 K/km instead of 6.5',
    ),
    _m(
        'gas-constant',
        ATM,
        'R_AIR_JPKGK = 287.05287',
        'R_AIR_JPKGK = 287.0',
        'specific gas constant of air off by 1.8e-4',
    ),
    _m(
        'tropopause-altitude',
        ATM,
        'TROPOPAUSE_M = 11000.0',
        'TROPOPAUSE_M = 11500.0',
        'tropopause at 11.5 km',
    ),
    _m('gravity', ATM, 'G0_MPS2 = 9.80665', 'G0_MPS2 = 9.81', 'standard gravity rounded to 9.81'),
    _m(
        'tropopause-pressure-density-exponent',
        ATM,
        'P_TROPOPAUSE_PA = P0_PA * (T_TROPOPAUSE_K / T0_K) ** _EXPONENT',
        'P_TROPOPAUSE_PA = P0_PA * (T_TROPOPAUSE_K / T0_K) ** (_EXPONENT - 1.0)',
        'pressure at 11 km (so the stratosphere density) with the density exponent',
    ),
    _m(
        'troposphere-pressure-exponent',
        ATM,
        'return P0_PA * ratio**_EXPONENT',
        'return P0_PA * ratio ** (_EXPONENT - 1.0)',
        'pressure_pa (telemetry) in the troposphere with the density exponent',
    ),
    _m(
        'sea-level-density-tropopause-T',
        ATM,
        'RHO0_KGPM3 = P0_PA / (R_AIR_JPKGK * T0_K)',
        'RHO0_KGPM3 = P0_PA / (R_AIR_JPKGK * T_TROPOPAUSE_K)',
        'sea-level density from the tropopause temperature',
    ),
    _m(
        'tropopause-density-sea-level-T',
        ATM,
        'RHO_TROPOPAUSE_KGPM3 = P_TROPOPAUSE_PA / (R_AIR_JPKGK * T_TROPOPAUSE_K)',
        'RHO_TROPOPAUSE_KGPM3 = P_TROPOPAUSE_PA / (R_AIR_JPKGK * T0_K)',
        'density at 11 km from the sea-level temperature (stratosphere 25 % light)',
    ),
    _m(
        'troposphere-density-exponent-off',
        ATM,
        'return RHO0_KGPM3 * math.exp(TROPOSPHERE_DENSITY_EXPONENT * log_ratio)',
        'return RHO0_KGPM3 * math.exp((TROPOSPHERE_DENSITY_EXPONENT + 0.01) * log_ratio)',
        'troposphere density exponent off by 0.01 (the law every engine evaluates)',
    ),
    _m(
        'troposphere-density-climbs',
        ATM,
        'log_ratio = math.log1p(-altitude_m / TROPOSPHERE_TOP_M)',
        'log_ratio = math.log1p(altitude_m / TROPOSPHERE_TOP_M)',
        'troposphere density that grows with altitude',
    ),
    _m(
        'stratosphere-density-half-decay',
        ATM,
        'return RHO_TROPOPAUSE_KGPM3 * math.exp(-(altitude_m - TROPOPAUSE_M) / _SCALE_HEIGHT_M)',
        'return RHO_TROPOPAUSE_KGPM3 * math.exp(-(altitude_m - TROPOPAUSE_M) / 2 / _SCALE_HEIGHT_M)',
        'stratosphere density decays half as fast (the law every engine evaluates)',
    ),
    _m(
        'density-series-third-order',
        ATM,
        '(1.0 - _C3 * s * (1.0 - _C4 * s))',
        '(1.0 - _C3 * s)',
        'the troposphere series of density_near_kgpm3 stops at s^3 (3e-13 off at the limit)',
    ),
    _m(
        'density-series-limit-loose',
        ATM,
        'DENSITY_SERIES_LIMIT = 1e-3',
        'DENSITY_SERIES_LIMIT = 1e-1',
        'the series is taken over steps where it is not exact (1e-6 off at s = 0.1)',
    ),
    _m(
        'density-series-step-from-start',
        DYN,
        'rho4 = density_near_kgpm3(h, rho, dt_s * k3[2])',
        'rho4 = density_near_kgpm3(h, rho, half * k3[2])',
        'k4 takes the density of the midpoint altitude',
    ),
    _m(
        'tropopause-layer-switch-late',
        ATM,
        '    if altitude_m < TROPOPAUSE_M:\n        log_ratio',
        '    if altitude_m < TROPOPAUSE_M + 500.0:\n        log_ratio',
        'troposphere law continued 500 m into the stratosphere',
    ),
    _m(
        'troposphere-density-array',
        ATM,
        '    troposphere = RHO0_KGPM3 * ratio**TROPOSPHERE_DENSITY_EXPONENT',
        '    troposphere = RHO0_KGPM3 * ratio ** (TROPOSPHERE_DENSITY_EXPONENT + 0.01)',
        'troposphere density of the array path (density_kgpm3 on arrays) only',
    ),
    # --- inflation law, stage by stage (Eq. 4) ---------------------------------------------
    _m(
        'initial-law-exponent-ignored',
        DYN,
        'fraction = clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent',
        'fraction = clip_unit(t_s / c.t_f1_s)',
        'initial inflation always linear, whatever n',
    ),
    _m(
        'initial-law-over-t_f2',
        DYN,
        'fraction = clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent',
        'fraction = clip_unit(t_s / c.t_f2_s) ** c.inflation_exponent',
        'initial inflation normalised by t_f2 (reaches only part of (CA)_D,2 at t_f1)',
    ),
    _m(
        'initial-law-drops-initial-area',
        DYN,
        'c.drag_area_initial_m2 + (c.drag_area_inflated_m2 - c.drag_area_initial_m2) * fraction',
        'c.drag_area_initial_m2 + c.drag_area_inflated_m2 * fraction',
        'initial inflation ends at (CA)_D,1 + (CA)_D,2 instead of (CA)_D,2',
    ),
    _m(
        'initial-law-has-lift',
        DYN,
        '        return drag, 0.0\n    if stage == FILLING:',
        '        return drag, c.lift_area_full_m2 * fraction\n    if stage == FILLING:',
        'lift during initial inflation (the paper has none before t_f1)',
    ),
    _m(
        'filling-lift-quadratic',
        DYN,
        'return drag, c.lift_area_full_m2 * fraction',
        'return drag, c.lift_area_full_m2 * fraction**2',
        'filling-stage lift law made quadratic (issue 13: passed all 279 tests)',
    ),
    _m(
        'filling-drag-quadratic',
        DYN,
        'drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction',
        'drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction**2',
        'filling-stage drag law made quadratic',
    ),
    _m(
        'filling-fraction-over-t_f2',
        DYN,
        'fraction = clip_unit((t_s - c.t_d_s) / (c.t_f2_s - c.t_d_s))',
        'fraction = clip_unit((t_s - c.t_d_s) / c.t_f2_s)',
        'filling fraction normalised by t_f2, not by the filling time t_f2 - t_f1',
    ),
    _m(
        'glide-no-lift',
        DYN,
        'return c.drag_area_full_m2, c.lift_area_full_m2',
        'return c.drag_area_full_m2, 0.0',
        'fully open canopy without lift (the glide law)',
    ),
    _m(
        'glide-areas-swapped',
        DYN,
        'return c.drag_area_full_m2, c.lift_area_full_m2',
        'return c.lift_area_full_m2, c.drag_area_full_m2',
        'fully open drag and lift areas swapped (glide at atan(L/D))',
    ),
    _m(
        'clip-removed',
        DYN,
        'return min(max(x, 0.0), 1.0)',
        'return x',
        'the stage fractions not clipped to [0, 1]',
        'every caller passes a time inside the stage it names (the engines never evaluate a'
        ' law across its kink: the kink spies check that), so the fraction is in [0, 1]'
        ' already and the clip never acts',
    ),
    _m(
        'stage-at-t_f1-in-initial',
        DYN,
        '    if t_s < c.t_f1_s:\n        return INITIAL_INFLATION\n    if t_s < c.t_r1_s:\n        return REEFED\n    if t_s < c.t_d_s:\n        return DISREEF\n    if t_s <= c.t_f2_s:',
        '    if t_s <= c.t_f1_s:\n        return INITIAL_INFLATION\n    if t_s < c.t_r1_s:\n        return REEFED\n    if t_s < c.t_d_s:\n        return DISREEF\n    if t_s <= c.t_f2_s:',
        'the instant t_f1 assigned to initial inflation instead of filling',
        'both laws give (CA)_D,2 and zero lift at t_f1 exactly, so every output is the same',
    ),
    _m(
        'step-at-t_f2-filling',
        DYN,
        '    if t_s >= c.t_f2_s:\n        return FULLY_OPEN\n',
        '    if t_s > c.t_f2_s:\n        return FULLY_OPEN\n',
        'the step starting exactly at t_f2 takes the filling law (clipped at fraction 1 it'
        ' gives the fully-open areas, so only the kink spy sees it)',
    ),
    # --- equations of motion ----------------------------------------------------------------
    _m(
        'path-angle-paper-sign',
        DYN,
        'du = q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along\n'
        '    dw = G0_MPS2 - q_over_mv * (drag_m2 * w_mps + lift_in_plane_m2 * u_mps)',
        'du = q_over_mv * (-lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along\n'
        '    dw = G0_MPS2 - q_over_mv * (drag_m2 * w_mps - lift_in_plane_m2 * u_mps)',
        "lift the other way: the paper's printed sign of the path-angle equation",
    ),
    _m(
        'lift-sign-downrange',
        DYN,
        'du = q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps)',
        'du = q_over_mv * (-lift_in_plane_m2 * w_mps - drag_m2 * u_mps)',
        'lift pushes the downrange speed the wrong way (du only)',
    ),
    _m(
        'drag-sign',
        DYN,
        'du = q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along\n'
        '    dw = G0_MPS2 - q_over_mv * (drag_m2 * w_mps + lift_in_plane_m2 * u_mps)',
        'du = q_over_mv * (lift_in_plane_m2 * w_mps + drag_m2 * u_mps) + shear_along\n'
        '    dw = G0_MPS2 - q_over_mv * (-drag_m2 * w_mps + lift_in_plane_m2 * u_mps)',
        'drag accelerates',
    ),
    _m(
        'gravity-downrange',
        DYN,
        'du = q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along\n    dw = G0_MPS2 - q_over_mv',
        'du = G0_MPS2 + q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along\n    dw = 0.0 - q_over_mv',
        'gravity along the downrange axis instead of down',
    ),
    _m(
        'gravity-sign',
        DYN,
        'dw = G0_MPS2 - q_over_mv',
        'dw = -G0_MPS2 - q_over_mv',
        'gravity pulls up',
    ),
    _m(
        'dynamic-pressure-no-half',
        DYN,
        '        0.5 / total_mass_kg,',
        '        1.0 / total_mass_kg,',
        'q = rho v^2 instead of rho v^2 / 2 in the equations of motion',
    ),
    _m(
        'equations-load-mass-only',
        DYN,
        '        0.5 / total_mass_kg,',
        '        0.5 / load_mass_kg,',
        'M = m_w in the equations (the parafoil mass forgotten)',
    ),
    _m(
        'total-mass-without-parafoil',
        DYN,
        '        total_mass_kg,\n        values[COLUMN.drag_area_initial_ratio]',
        '        load_mass_kg,\n        values[COLUMN.drag_area_initial_ratio]',
        'the total mass M = m_w (summary, glide step rate), equations unchanged',
    ),
    _m(
        'dynamic-pressure-linear-in-v',
        DYN,
        'q_over_mv = rho_kgpm3 * v_mps * c.half_inverse_mass_per_kg',
        'q_over_mv = rho_kgpm3 * c.half_inverse_mass_per_kg',
        'aerodynamic force proportional to v instead of v^2',
    ),
    _m(
        'density-at-sea-level',
        DYN,
        '    rho_kgpm3 = density_at_kgpm3(h_m)\n',
        '    rho_kgpm3 = density_at_kgpm3(0.0)\n',
        'density of sea level at every altitude (the fixed-step engines: stepper, batch)',
    ),
    _m(
        'speed-l1-norm',
        DYN,
        '    v_mps = math.sqrt(u_mps * u_mps + w_mps * w_mps)\n    q_over_mv',
        '    v_mps = abs(u_mps) + abs(w_mps)\n    q_over_mv',
        'speed as |u| + |w| in the aerodynamic force',
    ),
    _m(
        'altitude-rate-sign',
        DYN,
        'return du, dw, -w_mps, u_mps',
        'return du, dw, w_mps, u_mps',
        'dh/dt = +w: the drop climbs when it dives',
    ),
    _m(
        'downrange-rate-w',
        DYN,
        'return du, dw, -w_mps, u_mps',
        'return du, dw, -w_mps, w_mps',
        'dx/dt = w instead of u',
    ),
    _m(
        'aero-forces-no-half',
        DYN,
        'q_pa = 0.5 * density_at_kgpm3(h_m) * (u_mps * u_mps + w_mps * w_mps)',
        'q_pa = density_at_kgpm3(h_m) * (u_mps * u_mps + w_mps * w_mps)',
        "drag and lift in newtons (the node's aero_forces_n) with q = rho v^2",
    ),
    # --- Eq. 2 and the path rates -------------------------------------------------------------
    _m(
        'eq2-gravity-sign',
        DYN,
        'vertical = G0_MPS2 - accel_mps2 * sin_theta',
        'vertical = G0_MPS2 + accel_mps2 * sin_theta',
        'Eq. 2 with g + a sin(theta)',
    ),
    _m(
        'eq2-components-swapped',
        DYN,
        'horizontal = accel_mps2 * cos_theta',
        'horizontal = accel_mps2 * sin_theta',
        'Eq. 2 with a sin(theta) as the horizontal component',
    ),
    _m(
        'eq2-total-mass',
        DYN,
        'opening_force_n(accel, u_mps * inverse_v, w_mps * inverse_v, c.load_mass_kg)',
        'opening_force_n(accel, u_mps * inverse_v, w_mps * inverse_v, c.total_mass_kg)',
        'Eq. 2 with M = m_w + m_s instead of m_w',
    ),
    _m(
        'path-acceleration-sign',
        DYN,
        'return v, (u_mps * du + w_mps * dw) / v,',
        'return v, (u_mps * du - w_mps * dw) / v,',
        'dv/dt = (u du - w dw) / v',
    ),
    # --- t_f1, t_f2 and the derived constants (Eq. 3) -----------------------------------------
    _m(
        't_f1-uses-lambda-filling',
        DYN,
        't_f1 = lambda_initial * diameter_m / deploy_speed_mps',
        't_f1 = lambda_filling * diameter_m / deploy_speed_mps',
        't_f1 = lambda_2 D_0 / v_k',
    ),
    _m(
        't_f2-uses-lambda-initial',
        DYN,
        'return t_f1, t_f1 + lambda_filling * diameter_m / deploy_speed_mps',
        'return t_f1, t_f1 + lambda_initial * diameter_m / deploy_speed_mps',
        't_f2 = t_f1 + lambda_1 D_0 / v_k',
    ),
    _m(
        't_f2-without-t_f1',
        DYN,
        'return t_f1, t_f1 + lambda_filling * diameter_m / deploy_speed_mps',
        'return t_f1, lambda_filling * diameter_m / deploy_speed_mps',
        't_f2 = lambda_2 D_0 / v_k (filling time taken for its end)',
    ),
    _m(
        'nominal-diameter',
        DYN,
        'return math.sqrt(4.0 * canopy_area_m2 / math.pi)',
        'return math.sqrt(canopy_area_m2 / math.pi)',
        'D_0 = sqrt(A / pi), the radius',
    ),
    _m(
        'spread-area-from-full-ratio',
        DYN,
        'spread_m2 = values[COLUMN.drag_area_spread_ratio] * canopy_area_m2',
        'spread_m2 = values[COLUMN.drag_area_full_ratio] * canopy_area_m2',
        '(CA)_D,2 taken from the fully open ratio',
    ),
    _m(
        'lift-area-from-drag-ratio',
        DYN,
        '        values[COLUMN.lift_area_full_ratio] * canopy_area_m2,',
        '        values[COLUMN.drag_area_full_ratio] * canopy_area_m2,',
        '(CA)_L,s taken from the drag ratio',
    ),
    # --- defaults (the paper's validation case) -----------------------------------------------
    _m(
        'default-lambda-filling',
        SPE,
        "_spec('lambda_filling', 1.8,",
        "_spec('lambda_filling', 2.0,",
        'default lambda_2 = 2.0, not the paper 1.8',
    ),
    _m(
        'default-lambda-initial',
        SPE,
        "_spec('lambda_initial', 5.0,",
        "_spec('lambda_initial', 4.0,",
        'default lambda_1 = 4.0, not the paper 5',
    ),
    _m(
        'default-spread-drag-area',
        SPE,
        '        48.0 / 60.0,\n',
        '        46.0 / 60.0,\n',
        'default (CA)_D,2 = 46 m^2 on 60, not the paper 48',
    ),
    _m(
        'default-lift-area',
        SPE,
        '        34.8 / 60.0,\n',
        '        36.0 / 60.0,\n',
        'default (CA)_L,s = 36 m^2 on 60, not the paper 34.8',
    ),
    # --- classical Runge-Kutta and touchdown (stepper and batch) ------------------------------
    _m(
        'rk4-weights',
        DYN,
        '        u + sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),\n'
        '        w + sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),',
        '        u + sixth * (k1[0] + 3.0 * k2[0] + k3[0] + k4[0]),\n'
        '        w + sixth * (k1[1] + 3.0 * k2[1] + k3[1] + k4[1]),',
        'RK4 weights (1, 3, 1, 1) / 6 on u and w: consistent, second order only',
    ),
    _m(
        'rk4-k4-at-midpoint-time',
        DYN,
        'drag4, lift4 = aero_areas_m2(stage, t_s + dt_s, c)',
        'drag4, lift4 = aero_areas_m2(stage, t_s + half, c)',
        'k4 evaluates the inflation law at the midpoint time, not the step end',
    ),
    _m(
        'rk4-altitude-weights',
        DYN,
        '        h + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),',
        '        h + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k1[2]),',
        'RK4 altitude update with k1 for k4',
    ),
    _m(
        'touchdown-at-step-end',
        DYN,
        'return (h_start_m - ground_m) / (h_start_m - h_end_m)',
        'return 1.0',
        'touchdown placed at the end of the step that crosses h = 0',
    ),
    _m(
        'touchdown-altitude-not-zeroed',
        DYN,
        'return u1, w1, c.ground_altitude_m, x1, dt_s, True',
        'return u1, w1, h1, x1, dt_s, True',
        'the landed state keeps the full step altitude (below ground)',
    ),
    _m(
        'deployed-at-ground-flies',
        DYN,
        'return h_m <= c.ground_altitude_m and w_mps > 0.0',
        'return h_m < c.ground_altitude_m and w_mps > 0.0',
        'a drop deployed at h = 0 heading down is integrated (underground)',
    ),
    # --- the stepper's loop (kernels.advance) -------------------------------------------------
    _m(
        'stepper-t_f1-not-cut',
        KER,
        '        if t < c.t_f1_s < end:\n            end = c.t_f1_s\n',
        '',
        'fixed steps run across t_f1',
    ),
    _m(
        'stepper-t_f2-not-cut',
        KER,
        '        if t < c.t_f2_s < end:\n            end = c.t_f2_s\n',
        '',
        'fixed steps run across t_f2',
    ),
    _m(
        'stepper-double-step',
        KER,
        'end = min(end, t + step_s)',
        'end = min(end, t + 2.0 * step_s)',
        'stepper steps twice as long as step_s',
    ),
    _m(
        'stepper-landing-time-at-step-end',
        KER,
        't = t + dt if landed else end',
        't = end',
        'the time of touchdown set to the end of the step that crossed h = 0',
    ),
    _m(
        'start-angle-swapped',
        DYN,
        'return speed * math.cos(theta), speed * math.sin(theta),',
        'return speed * math.sin(theta), speed * math.cos(theta),',
        'every engine starts with u and w swapped (dynamics.initial_state)',
    ),
    # --- the solver -----------------------------------------------------------------------------
    _m(
        'solver-peak-unrefined',
        KER,
        'while hi - lo > xtol:',
        'while False:',
        'peak force from the 512-point grid and two probes only, no golden search',
    ),
    _m('solver-loose-tolerance', SOL, '_RTOL = 1e-10', '_RTOL = 1e-5', 'the solver at rtol 1e-5'),
    _m(
        'solver-error-norm-loose',
        KER,
        'norm = math.sqrt(norm / size)',
        'norm = math.sqrt(norm / (100.0 * size))',
        'Dormand-Prince error norm ten times too small (tolerance 10x loose)',
    ),
    _m(
        'solver-weight-wrong',
        KER,
        'RK_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])',
        'RK_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 12 / 84])',
        'a Dormand-Prince weight wrong (weights no longer sum to 1)',
    ),
    _m(
        'solver-dense-output-cubic',
        KER,
        'x * (q[i, 1] + x * (q[i, 2] + x * q[i, 3]))',
        'x * (q[i, 1] + x * q[i, 2])',
        'dense output truncated to third order (time series, peak, touchdown)',
    ),
    _m(
        'solver-touchdown-missed',
        KER,
        'return 0 if reaches_ground(y_old[2], y_new[2], c.ground_altitude_m) else -1',
        'return -1',
        'the solver never detects touchdown',
    ),
    _m(
        'solver-full-open-at-t_f1',
        SOL,
        'at_open = _segment_at(segments, t_f2).state(t_f2)',
        'at_open = _segment_at(segments, flown.t_f1_s).state(flown.t_f1_s)',
        'path_angle_full_open_deg and altitude_loss_opening_m taken at t_f1',
    ),
    _m(
        'solver-altitude-loss-sign',
        SOL,
        'inputs.deploy_altitude_m - float(at_open[2]) if at_open',
        'float(at_open[2]) - inputs.deploy_altitude_m if at_open',
        'altitude_loss_opening_m with the wrong sign',
    ),
    # --- the batch --------------------------------------------------------------------------------
    _m(
        'batch-touchdown-not-counted',
        KER,
        '            if landed_here:\n                if f_land > best_f:',
        '            if landed_here:\n                if False:',
        'batch: the force at touchdown never counts',
    ),
    _m(
        'batch-parabola-vertex',
        KER,
        'offset = 0.5 * (fm - fp) / curvature',
        'offset = 0.25 * (fm - fp) / curvature',
        "batch: the parabola's vertex misplaced (half the offset)",
    ),
    _m(
        'batch-peak-never-refined',
        KER,
        '    if factor <= 1.0:\n',
        '    if True:\n',
        "batch: the stage's step never follows the peak's error bound (80 steps whatever t_f1)",
    ),
    _m(
        'batch-grid-not-graded',
        KER,
        '        return 1.0 / c.inflation_exponent\n',
        '        return 1.0\n',
        'batch: uniform grid in initial inflation for n < 1 (t^n singular at 0)',
    ),
    _m(
        'batch-coarse-initial-stage',
        BAT,
        'STEPS_INITIAL_INFLATION = 80',
        'STEPS_INITIAL_INFLATION = 20',
        'batch: 20 RK4 steps over initial inflation instead of 80',
    ),
    _m(
        'batch-landed-stage-not-refined',
        KER,
        '    if f_peak < best_f or steps >= max_steps:\n',
        '    if landed or f_peak < best_f or steps >= max_steps:\n',
        'batch: a stage that ends at touchdown is never refined (the 600 s glide peak 23 ms late)',
    ),
    _m(
        'batch-glide-unstable-step',
        BAT,
        'GLIDE_RATE_STEP_PRODUCT = 0.5',
        'GLIDE_RATE_STEP_PRODUCT = 4.0',
        'batch: glide step beyond RK4 stability (rate x step = 4 > 2.8)',
    ),
    _m(
        'batch-columns-ignored',
        BAT,
        'rows[:, k] = x[:, names.index(name)] if name in names else getattr(base, name)',
        'rows[:, k] = getattr(base, name)',
        'batch: every drop is the base case',
    ),
    _m(
        'batch-start-from-the-first-row',
        KER,
        'u, w, h, _ = initial_state(values)\n        theta_s = ',
        'u, w, h, _ = initial_state(samples[0])\n        theta_s = ',
        "batch: every drop starts from the first row's speed, altitude and angle",
    ),
    _m(
        'snatch-peak-at-a-quarter-period',
        DYN,
        't_peak = max(math.acos(s.damping_ratio) - alpha, 0.0) / omega_d',
        't_peak = max(0.5 * math.pi - alpha, 0.0) / omega_d',
        "snatch: the tension's peak taken where the undamped one is (0.5 % low at zeta 0.1)",
    ),
    _m(
        'snatch-line-force-without-the-tension',
        KER,
        'forces[k] = state_force_n(stage_at(t, c), t, u, w, h, c)[1] + snatch_tension_n(t, s)',
        'forces[k] = state_force_n(stage_at(t, c), t, u, w, h, c)[1]',
        'snatch: the line force over the snatch is F_k alone (peak_line_force_n = peak_force_n)',
    ),
)
