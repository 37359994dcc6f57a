# ruff: noqa: E501  (snippets are exact source lines)
"""The mutants of `make mutate`: one textual change each to a copy of parafoil_sim.

Each row is (name, file under parafoil_sim/, exact source snippet, replacement, what it
breaks, and why it is equivalent if it is expected to survive). The snippet must occur
exactly once in the file; when the code has moved, run_mutants.py stops with
'snippet not found' naming the row, so that the row can be retargeted rather than silently
skipped. Written against the code of commit 9619247.
"""

from typing import NamedTuple, Optional


class Mutant(NamedTuple):
    name: str
    file: str
    snippet: str
    replacement: str
    breaks: str
    equivalent: Optional[str] = None


MUTANTS = (
    # --- atmosphere: constants and layer laws --------------------------------------------
    Mutant(
        'stratosphere-scale-height-sea-level-T',
        'model/atmosphere.py',
        '_SCALE_HEIGHT_M = R_AIR_JPKGK * T_TROPOPAUSE_K / G0_MPS2',
        '_SCALE_HEIGHT_M = R_AIR_JPKGK * T0_K / G0_MPS2',
        'isothermal layer: scale height from 288.15 K instead of 216.65 K (issue 13)',
    ),
    Mutant(
        'troposphere-density-pressure-exponent',
        'model/atmosphere.py',
        'TROPOSPHERE_DENSITY_EXPONENT = _EXPONENT - 1.0',
        'TROPOSPHERE_DENSITY_EXPONENT = _EXPONENT',
        'troposphere density with the pressure exponent g/(R L), not g/(R L) - 1 (issue 13)',
    ),
    Mutant(
        'lapse-rate',
        'model/atmosphere.py',
        'LAPSE_KPM = 0.0065',
        'LAPSE_KPM = 0.0060',
        'troposphere lapse rate 6.0 K/km instead of 6.5',
    ),
    Mutant(
        'gas-constant',
        'model/atmosphere.py',
        'R_AIR_JPKGK = 287.05287',
        'R_AIR_JPKGK = 287.0',
        'specific gas constant of air off by 1.8e-4',
    ),
    Mutant(
        'tropopause-altitude',
        'model/atmosphere.py',
        'TROPOPAUSE_M = 11000.0',
        'TROPOPAUSE_M = 11500.0',
        'tropopause at 11.5 km',
    ),
    Mutant(
        'gravity',
        'model/atmosphere.py',
        'G0_MPS2 = 9.80665',
        'G0_MPS2 = 9.81',
        'standard gravity rounded to 9.81',
    ),
    Mutant(
        'troposphere-pressure-exponent',
        'model/atmosphere.py',
        '1.0) / T0_K) ** _EXPONENT',
        '1.0) / T0_K) ** (_EXPONENT - 1.0)',
        'troposphere pressure with the density exponent',
    ),
    Mutant(
        'stratosphere-density-scalar',
        'model/atmosphere.py',
        'return RHO_TROPOPAUSE_KGPM3 * math.exp(-(altitude_m - TROPOPAUSE_M) / _SCALE_HEIGHT_M)',
        'return RHO_TROPOPAUSE_KGPM3 * math.exp(-(altitude_m - TROPOPAUSE_M) / 2 / _SCALE_HEIGHT_M)',
        'stratosphere density (float path: solver and stepper) decays half as fast',
    ),
    Mutant(
        'troposphere-density-array',
        'model/atmosphere.py',
        '    troposphere = RHO0_KGPM3 * ratio**TROPOSPHERE_DENSITY_EXPONENT',
        '    troposphere = RHO0_KGPM3 * ratio ** (TROPOSPHERE_DENSITY_EXPONENT + 0.01)',
        'troposphere density of the array path (time series, batch above 11 km) only',
    ),
    # --- inflation law, stage by stage -----------------------------------------------------
    Mutant(
        'initial-law-exponent-ignored',
        'model/dynamics.py',
        'fraction = _clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent',
        'fraction = _clip_unit(t_s / c.t_f1_s)',
        'initial inflation always linear, whatever n',
    ),
    Mutant(
        'initial-law-over-t_f2',
        'model/dynamics.py',
        'fraction = _clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent',
        'fraction = _clip_unit(t_s / c.t_f2_s) ** c.inflation_exponent',
        'initial inflation normalised by t_f2 (reaches only part of (CA)_D,2 at t_f1)',
    ),
    Mutant(
        'initial-law-drops-initial-area',
        'model/dynamics.py',
        'drag = c.drag_area_initial_m2 + (c.drag_area_spread_m2 - c.drag_area_initial_m2) * fraction',
        'drag = c.drag_area_initial_m2 + c.drag_area_spread_m2 * fraction',
        'initial inflation ends at (CA)_D,1 + (CA)_D,2 instead of (CA)_D,2',
    ),
    Mutant(
        'filling-lift-quadratic',
        'model/dynamics.py',
        'return drag, c.lift_area_full_m2 * fraction',
        'return drag, c.lift_area_full_m2 * fraction**2',
        'filling-stage lift law made quadratic (issue 13: passed all 279 tests)',
    ),
    Mutant(
        'filling-drag-quadratic',
        'model/dynamics.py',
        'drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction',
        'drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction**2',
        'filling-stage drag law made quadratic',
    ),
    Mutant(
        'glide-no-lift',
        'model/dynamics.py',
        'return c.drag_area_full_m2, c.lift_area_full_m2',
        'return c.drag_area_full_m2, 0.0',
        'fully open canopy without lift (the glide law)',
    ),
    Mutant(
        'glide-areas-swapped',
        'model/dynamics.py',
        'return c.drag_area_full_m2, c.lift_area_full_m2',
        'return c.lift_area_full_m2, c.drag_area_full_m2',
        'fully open drag and lift areas swapped (glide at atan(L/D))',
    ),
    Mutant(
        'stage-at-t_f1-in-initial',
        'model/dynamics.py',
        '        if t_s < self.t_f1_s:\n            return Stage.INITIAL_INFLATION',
        '        if t_s <= self.t_f1_s:\n            return Stage.INITIAL_INFLATION',
        'the instant t_f1 assigned to initial inflation instead of filling',
        'both laws give (CA)_D,2 and zero lift at t_f1 exactly, so every output is the same',
    ),
    # --- equations of motion --------------------------------------------------------------
    Mutant(
        'path-angle-paper-sign',
        'model/dynamics.py',
        'dtheta = (G0_MPS2 * cos_theta - q_over_m * lift_m2) / v_mps',
        'dtheta = (q_over_m * lift_m2 - G0_MPS2 * cos_theta) / v_mps',
        "the paper's printed sign of the path-angle equation",
    ),
    Mutant(
        'drag-sign',
        'model/dynamics.py',
        'dv = G0_MPS2 * sin_theta - q_over_m * drag_m2',
        'dv = G0_MPS2 * sin_theta + q_over_m * drag_m2',
        'drag accelerates',
    ),
    Mutant(
        'gravity-component',
        'model/dynamics.py',
        'dv = G0_MPS2 * sin_theta - q_over_m * drag_m2',
        'dv = G0_MPS2 * cos_theta - q_over_m * drag_m2',
        'gravity along the path with cos instead of sin',
    ),
    Mutant(
        'dynamic-pressure-no-half',
        'model/dynamics.py',
        'q_over_m = 0.5 * density_kgpm3(h_m) * v_mps * v_mps / c.total_mass_kg',
        'q_over_m = density_kgpm3(h_m) * v_mps * v_mps / c.total_mass_kg',
        'q = rho v^2 instead of rho v^2 / 2 (solver and stepper)',
    ),
    Mutant(
        'equations-load-mass-only',
        'model/dynamics.py',
        'q_over_m = 0.5 * density_kgpm3(h_m) * v_mps * v_mps / c.total_mass_kg',
        'q_over_m = 0.5 * density_kgpm3(h_m) * v_mps * v_mps / c.load_mass_kg',
        'M = m_w in the equations (the parafoil mass forgotten)',
    ),
    Mutant(
        'altitude-rate-sign',
        'model/dynamics.py',
        'return dv, dtheta, -v_mps * sin_theta, v_mps * cos_theta',
        'return dv, dtheta, v_mps * sin_theta, v_mps * cos_theta',
        'dh/dt = +v sin(theta): the drop climbs when it dives',
    ),
    # --- Eq. 2 -------------------------------------------------------------------------------
    Mutant(
        'eq2-gravity-sign',
        'model/dynamics.py',
        'vertical = G0_MPS2 - accel_mps2 * sin_theta',
        'vertical = G0_MPS2 + accel_mps2 * sin_theta',
        'Eq. 2 with g + a sin(theta)',
    ),
    Mutant(
        'eq2-components-swapped',
        'model/dynamics.py',
        'horizontal = accel_mps2 * cos_theta',
        'horizontal = accel_mps2 * sin_theta',
        'Eq. 2 with a sin(theta) as the horizontal component',
    ),
    # --- t_f1, t_f2, inputs -------------------------------------------------------------------
    Mutant(
        't_f1-uses-lambda-filling',
        'model/parameters.py',
        'return self.lambda_initial * self.nominal_diameter_m / self.deploy_speed_mps',
        'return self.lambda_filling * self.nominal_diameter_m / self.deploy_speed_mps',
        't_f1 = lambda_2 D_0 / v_k',
    ),
    Mutant(
        't_f2-uses-lambda-initial',
        'model/parameters.py',
        'return self.t_f1_s + self.lambda_filling * self.nominal_diameter_m / self.deploy_speed_mps',
        'return self.t_f1_s + self.lambda_initial * self.nominal_diameter_m / self.deploy_speed_mps',
        't_f2 = t_f1 + lambda_1 D_0 / v_k',
    ),
    Mutant(
        'nominal-diameter',
        'model/parameters.py',
        'return math.sqrt(4.0 * self.canopy_area_m2 / math.pi)',
        'return math.sqrt(self.canopy_area_m2 / math.pi)',
        'D_0 = sqrt(A / pi), the radius',
    ),
    Mutant(
        'total-mass-without-parafoil',
        'model/parameters.py',
        'return self.load_mass_kg + self.parafoil_mass_kg',
        'return self.load_mass_kg',
        'M = m_w everywhere',
    ),
    Mutant(
        'default-lambda-filling',
        'model/parameters.py',
        "_spec('lambda_filling', 1.8,",
        "_spec('lambda_filling', 2.0,",
        'default lambda_2 = 2.0, not the paper 1.8',
    ),
    Mutant(
        'default-spread-drag-area',
        'model/parameters.py',
        '        48.0 / 60.0,\n',
        '        46.0 / 60.0,\n',
        'default (CA)_D,2 = 46 m^2 on 60, not the paper 48',
    ),
    # --- the solver -------------------------------------------------------------------------
    Mutant(
        'solver-peak-unrefined',
        'model/solver.py',
        'if result.success and -result.fun >= force[i]:',
        'if False:',
        'peak force from the 512-point grid only, not refined',
    ),
    Mutant(
        'solver-loose-tolerance',
        'model/solver.py',
        '_RTOL = 1e-10',
        '_RTOL = 1e-5',
        'the solver at rtol 1e-5',
    ),
    Mutant(
        'solver-touchdown-missed',
        'model/solver.py',
        'touchdown.direction = -1',
        'touchdown.direction = 1',
        'touchdown event only when climbing through h = 0',
    ),
    Mutant(
        'solver-full-open-at-t_f1',
        'model/solver.py',
        'at_open = _segment_at(segments, inputs.t_f2_s).state(inputs.t_f2_s)',
        'at_open = _segment_at(segments, inputs.t_f2_s).state(inputs.t_f1_s)',
        'path_angle_full_open_deg and altitude_loss_opening_m taken at t_f1',
    ),
    Mutant(
        'solver-altitude-loss-sign',
        'model/solver.py',
        'inputs.deploy_altitude_m - float(at_open[2]) if at_open',
        'float(at_open[2]) - inputs.deploy_altitude_m if at_open',
        'altitude_loss_opening_m with the wrong sign',
    ),
    Mutant(
        'solver-force-with-total-mass',
        'model/solver.py',
        'return opening_force_n(accel, theta, constants.load_mass_kg)',
        'return opening_force_n(accel, theta, constants.total_mass_kg)',
        'Eq. 2 with M = m_w + m_s instead of m_w (peak and force_at)',
    ),
    # --- the stepper -------------------------------------------------------------------------
    Mutant(
        'stepper-kinks-not-cut',
        'model/stepper.py',
        'if self._t < kink < end:',
        'if False:',
        'fixed steps run across t_f1 and t_f2',
    ),
    Mutant(
        'stepper-rk4-weights',
        'model/stepper.py',
        'sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)',
        'sixth * (k1 + 3.0 * k2 + 1.0 * k3 + k4)',
        'RK4 weights (1, 3, 1, 1) / 6: consistent, second order only',
    ),
    Mutant(
        'stepper-step-at-t_f2-filling',
        'model/stepper.py',
        'if t_s < self._kinks[1]:',
        'if t_s <= self._kinks[1]:',
        'the step starting exactly at t_f2 takes the filling law (clipped at fraction 1 it'
        ' gives the fully-open areas, so only the kink spy sees it)',
    ),
    Mutant(
        'stepper-touchdown-at-step-end',
        'model/stepper.py',
        'fraction = self._y[2] / (self._y[2] - y_next[2])',
        'fraction = 1.0',
        'touchdown placed at the end of the step that crosses h = 0',
    ),
    # --- the batch ---------------------------------------------------------------------------
    Mutant(
        'batch-t_f2',
        'model/batch.py',
        "t_f2 = t_f1 + values['lambda_filling'] * diameter / speed",
        "t_f2 = t_f1 + values['lambda_initial'] * diameter / speed",
        'batch: t_f2 = t_f1 + lambda_1 D_0 / v_k',
    ),
    Mutant(
        'batch-lift-sign',
        'model/batch.py',
        '            du -= tmp\n',
        '            du += tmp\n',
        'batch: lift pushes the downrange speed the wrong way',
    ),
    Mutant(
        'batch-troposphere-exponent',
        'model/batch.py',
        'out *= TROPOSPHERE_DENSITY_EXPONENT',
        'out *= TROPOSPHERE_DENSITY_EXPONENT + 1.0',
        "batch's fast troposphere density with the pressure exponent",
    ),
    Mutant(
        'batch-always-troposphere',
        'model/batch.py',
        'troposphere=ceiling_m + 1.0 < TROPOPAUSE_M',
        'troposphere=True',
        'batch: troposphere law above 11 km',
    ),
    Mutant(
        'batch-eq2-gravity-sign',
        'model/batch.py',
        'np.subtract(G0_MPS2, f, out=f)',
        'np.add(G0_MPS2, f, out=f)',
        'batch: Eq. 2 with g + a sin(theta)',
    ),
    Mutant(
        'batch-touchdown-not-counted',
        'model/batch.py',
        'better = force > best_f[idx]',
        'better = force > np.inf',
        'batch: the force at touchdown never counts',
    ),
    Mutant(
        'batch-parabola-vertex',
        'model/batch.py',
        'offset = 0.5 * (fm - fp) / curvature',
        'offset = 0.25 * (fm - fp) / curvature',
        "batch: the parabola's vertex misplaced (half the offset)",
    ),
    Mutant(
        'batch-coarse-initial-stage',
        'model/batch.py',
        'STEPS_INITIAL_INFLATION = 80',
        'STEPS_INITIAL_INFLATION = 20',
        'batch: 20 RK4 steps over initial inflation instead of 80',
    ),
)
