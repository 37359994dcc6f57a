"""The equations of the opening, written once: constants, law, right-hand side, Eq. 2, ground.

Derived constants, inflation law, right-hand side, Eq. 2, touchdown and the
deployed-on-the-ground check.

Every function here is a plain Python function of floats (``math`` only, no numpy), so that
it reads like the equations in ``docs/model.md``. The engines evaluate these very functions:
:mod:`.compiled` compiles them with numba (the functions they call are swapped for their
compiled selves, nothing is rewritten), and the solver, the stepper and the batch are loops
around the compiled definitions. Called from Python they run as they are (slowly, exactly).

State ``(u, w, h, x)``: downrange speed ``u = v cos(theta)``, downward speed
``w = v sin(theta)`` (m/s), altitude ``h`` and downrange distance ``x`` (m), with ``v`` the
speed along the path and ``theta`` the path angle below the horizon. Time ``t = 0`` at line
stretch. Drag acts against the velocity and lift normal to it::

    du/dt = q ((CA)_L w - (CA)_D u) / (M v)
    dw/dt = g - q ((CA)_D w + (CA)_L u) / (M v)
    dh/dt = -w,  dx/dt = u,  q = rho(h) v^2 / 2

which is the path form with the physical sign of the path-angle equation::

    dv/dt     = g sin(theta) - q (CA)_D / M
    dtheta/dt = (g cos(theta) - q (CA)_L / M) / v

(the paper prints ``M v dtheta/dt = L - M g cos(theta)``; see docs/model.md for why that sign
loops the trajectory over).
"""

import enum
import math
from typing import NamedTuple

from .atmosphere import density_at_kgpm3, density_near_kgpm3, G0_MPS2
from .input_specs import COLUMN

#: Stage numbers, as plain ints so the compiled code compares integers. The paper's three
#: keep their numbers; the reefed stage's two (opening_stages.md) come after them.
INITIAL_INFLATION = 0
FILLING = 1
FULLY_OPEN = 2
REEFED = 3
DISREEF = 4
#: The stages in the order a drop flies them; without a reefed stage REEFED and DISREEF
#: last no time (t_r1 = t_d = t_f1) and are skipped.
STAGE_ORDER = (INITIAL_INFLATION, REEFED, DISREEF, FILLING, FULLY_OPEN)


class Stage(enum.IntEnum):
    """The stages of the inflation law, in the order a drop flies them (:data:`STAGE_ORDER`).

    Kinks separate them at t_f1, t_r1, t_d and t_f2; without a reefed stage only the
    paper's three are flown (kinks at t_f1 and t_f2).
    """

    INITIAL_INFLATION = INITIAL_INFLATION
    REEFED = REEFED
    DISREEF = DISREEF
    FILLING = FILLING
    FULLY_OPEN = FULLY_OPEN


class DropConstants(NamedTuple):
    """The derived constants of one drop (floats; a named tuple so numba can take it).

    With a reefed stage (``drag_area_reefed_m2`` > 0) the disreef inflation and the filling
    are timed by the speed at disreef v(t_r1), known only once the flight gets there: until
    then ``t_d_s`` and ``t_f2_s`` are infinite, and an engine that reaches t_r1 goes on with
    :func:`disreef_constants`. Without one, t_r1 = t_d = t_f1 and the law is the paper's.
    """

    load_mass_kg: float
    total_mass_kg: float
    drag_area_initial_m2: float
    drag_area_spread_m2: float
    drag_area_full_m2: float
    lift_area_full_m2: float
    inflation_exponent: float
    t_f1_s: float
    t_f2_s: float
    half_inverse_mass_per_kg: float  # 1 / (2 M), for q / (M v) = rho v / (2 M)
    ground_altitude_m: float  # touchdown where h reaches it
    drag_area_reefed_m2: float  # r A; 0 without a reefed stage
    drag_area_inflated_m2: float  # the initial inflation's end: r A if reefed, else (CA)_D,2
    t_r1_s: float  # disreef, t_f1 + t_r (t_f1 without a reefed stage)
    t_d_s: float  # end of the disreef inflation, start of filling (t_f1 without)
    disreef_length_m: float  # lambda_d D_0: t_d - t_r1 = lambda_d D_0 / v(t_r1)
    filling_length_m: float  # lambda_2 D_0: t_f2 - t_d = lambda_2 D_0 / v(t_r1) after disreef

    @classmethod
    def from_inputs(cls, inputs) -> 'DropConstants':
        """Derive the constants of one validated :class:`OpeningInputs`."""
        return drop_constants(inputs.row())

    def stage_start_s(self, stage: int) -> float:
        """Time at which ``stage`` begins, s."""
        return (0.0, self.t_d_s, self.t_f2_s, self.t_f1_s, self.t_r1_s)[stage]

    def stage_end_s(self, stage: int, glide_duration_s: float) -> float:
        """Time at which ``stage`` ends, s: the next one's start (the glide's window end)."""
        return stage_end_s(stage, self, glide_duration_s)

    def stage_at(self, t_s: float) -> Stage:
        """Stage that holds time ``t_s``: t_f1 belongs to filling, as in Eq. 4."""
        return Stage(stage_at(t_s, self))


def nominal_diameter_m(canopy_area_m2):
    """Nominal diameter D_0 = sqrt(4 A / pi), m."""
    return math.sqrt(4.0 * canopy_area_m2 / math.pi)


def opening_times_s(canopy_area_m2, deploy_speed_mps, lambda_initial, lambda_filling):
    """End of initial inflation and of filling, ``(t_f1, t_f2)``, s (Eq. 3).

    t_f1 = lambda_1 D_0 / v_k and t_f2 = t_f1 + lambda_2 D_0 / v_k.
    """
    diameter_m = nominal_diameter_m(canopy_area_m2)
    t_f1 = lambda_initial * diameter_m / deploy_speed_mps
    return t_f1, t_f1 + lambda_filling * diameter_m / deploy_speed_mps


def drop_constants(values):
    """The derived constants of a drop: masses, the areas ((CA) = ratio A), the stage times.

    ``values``: the drop's inputs in :data:`~.input_specs.INPUT_ORDER` (a row of the batch, or
    :meth:`OpeningInputs.row`), read by :data:`~.input_specs.COLUMN`.
    """
    load_mass_kg = values[COLUMN.load_mass_kg]
    total_mass_kg = load_mass_kg + values[COLUMN.parafoil_mass_kg]
    canopy_area_m2 = values[COLUMN.canopy_area_m2]
    t_f1, t_f2 = opening_times_s(
        canopy_area_m2,
        values[COLUMN.deploy_speed_mps],
        values[COLUMN.lambda_initial],
        values[COLUMN.lambda_filling],
    )
    diameter_m = nominal_diameter_m(canopy_area_m2)
    spread_m2 = values[COLUMN.drag_area_spread_ratio] * canopy_area_m2
    reefed_m2 = values[COLUMN.reefing_drag_area_ratio] * canopy_area_m2
    t_r1, t_d, inflated_m2 = t_f1, t_f1, spread_m2
    if reefed_m2 > 0.0:  # t_d and t_f2 wait for the speed at disreef (disreef_constants)
        t_r1, t_d, t_f2, inflated_m2 = (
            t_f1 + values[COLUMN.reefing_duration_s],
            math.inf,
            math.inf,
            reefed_m2,
        )
    return DropConstants(
        load_mass_kg,
        total_mass_kg,
        values[COLUMN.drag_area_initial_ratio] * canopy_area_m2,
        spread_m2,
        values[COLUMN.drag_area_full_ratio] * canopy_area_m2,
        values[COLUMN.lift_area_full_ratio] * canopy_area_m2,
        values[COLUMN.inflation_exponent],
        t_f1,
        t_f2,
        0.5 / total_mass_kg,
        values[COLUMN.ground_altitude_m],
        reefed_m2,
        inflated_m2,
        t_r1,
        t_d,
        values[COLUMN.lambda_disreef] * diameter_m,
        values[COLUMN.lambda_filling] * diameter_m,
    )


def has_reefed_stage(c):
    """True for a drop with a reefed stage (r > 0 and t_r > 0; the inputs refuse one alone)."""
    return c.drag_area_reefed_m2 > 0.0


def disreef_pending(c, t_s):
    """True where a reefed drop at ``t_s`` has reached disreef t_r1 without its times yet."""
    return math.isinf(c.t_d_s) and t_s >= c.t_r1_s


def disreef_constants(c, speed_mps):
    """The constants from disreef on: t_d and t_f2 from the speed at disreef v(t_r1).

    t_d = t_r1 + lambda_d D_0 / v(t_r1) and t_f2 = t_d + lambda_2 D_0 / v(t_r1) (the paper
    times its stages by the speed at line stretch; after a reefed stage that speed is long
    gone). Every other constant is ``c``'s.
    """
    t_d = c.t_r1_s + c.disreef_length_m / speed_mps
    return DropConstants(
        c.load_mass_kg,
        c.total_mass_kg,
        c.drag_area_initial_m2,
        c.drag_area_spread_m2,
        c.drag_area_full_m2,
        c.lift_area_full_m2,
        c.inflation_exponent,
        c.t_f1_s,
        t_d + c.filling_length_m / speed_mps,
        c.half_inverse_mass_per_kg,
        c.ground_altitude_m,
        c.drag_area_reefed_m2,
        c.drag_area_inflated_m2,
        c.t_r1_s,
        t_d,
        c.disreef_length_m,
        c.filling_length_m,
    )


def stage_end_s(stage, c, glide_duration_s):
    """Time at which ``stage`` ends, s: t_f1, t_r1, t_d, t_f2, or t_f2 + the glide."""
    if stage == INITIAL_INFLATION:
        return c.t_f1_s
    if stage == REEFED:
        return c.t_r1_s
    if stage == DISREEF:
        return c.t_d_s
    if stage == FILLING:
        return c.t_f2_s
    return c.t_f2_s + glide_duration_s


def initial_state(values):
    """State ``(u, w, h, x)`` at line stretch from a drop's inputs (as :func:`drop_constants`)."""
    theta = math.radians(values[COLUMN.deploy_angle_deg])
    speed = values[COLUMN.deploy_speed_mps]
    return speed * math.cos(theta), speed * math.sin(theta), values[COLUMN.deploy_altitude_m], 0.0


def stage_at(t_s, c):
    """Stage that holds time ``t_s`` (t_f1 belongs to filling, t_f2 too).

    With a reefed stage t_f1 belongs to it, t_r1 to the disreef inflation and t_d to filling.
    """
    if t_s < c.t_f1_s:
        return INITIAL_INFLATION
    if t_s < c.t_r1_s:
        return REEFED
    if t_s < c.t_d_s:
        return DISREEF
    if t_s <= c.t_f2_s:
        return FILLING
    return FULLY_OPEN


def clip_unit(x):
    """``x`` clipped to [0, 1]."""
    return min(max(x, 0.0), 1.0)


def aero_areas_m2(stage, t_s, c):
    """Drag and lift areas ``((CA)_D, (CA)_L)`` in m^2 at time ``t_s`` within ``stage`` (Eq. 4).

    The caller says which stage the time lies in, so that an integrator working stage by
    stage never evaluates the law of the neighbouring stage across a kink. The initial
    inflation opens to (CA)_D,2, or to r A with a reefed stage; then (opening_stages.md) the
    reefed stage holds r A to t_r1 and the disreef inflation opens from r A to (CA)_D,2 by
    the initial law's power, to t_d, where the filling starts (at t_f1 without one).
    """
    if stage == INITIAL_INFLATION:
        fraction = clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent
        drag = (
            c.drag_area_initial_m2 + (c.drag_area_inflated_m2 - c.drag_area_initial_m2) * fraction
        )
        return drag, 0.0
    if stage == FILLING:
        fraction = clip_unit((t_s - c.t_d_s) / (c.t_f2_s - c.t_d_s))
        drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction
        return drag, c.lift_area_full_m2 * fraction
    if stage == REEFED:
        return c.drag_area_reefed_m2, 0.0
    if stage == DISREEF:
        fraction = clip_unit((t_s - c.t_r1_s) / (c.t_d_s - c.t_r1_s)) ** c.inflation_exponent
        drag = c.drag_area_reefed_m2 + (c.drag_area_spread_m2 - c.drag_area_reefed_m2) * fraction
        return drag, 0.0
    return c.drag_area_full_m2, c.lift_area_full_m2


def slopes(stage, t_s, u_mps, w_mps, h_m, c):
    """The right-hand side: ``(du/dt, dw/dt, dh/dt, dx/dt)`` at a state within ``stage``."""
    return step_start(stage, t_s, u_mps, w_mps, h_m, c)[0]


def air_accelerations(
    drag_m2, lift_m2, u_mps, w_mps, rho_kgpm3, c, cos_bank, sin_bank, shear_along, shear_across
):  # fmt: skip
    """The law of motion through the air: ``(du/dt, dw/dt, dpsi/dt)``, written once.

    ``u`` is the horizontal speed through the air along the heading psi, ``w`` the downward
    speed (m/s). Drag acts against the velocity; lift normal to it, tilted out of the
    vertical plane by the bank (``cos_bank``, ``sin_bank``), turns the heading; the shear of a
    wind profile (``s = -(dw/dh) dh/dt``, m/s^2) along and across the heading
    (``s_E sin(psi) + s_N cos(psi)``, ``s_E cos(psi) - s_N sin(psi)``) accelerates the air
    past the load::

        du/dt   = q ((CA)_L cos(phi) w - (CA)_D u) / (M v) + s_along
        dw/dt   = g - q ((CA)_D w + (CA)_L cos(phi) u) / (M v)
        dpsi/dt = (q (CA)_L sin(phi) / M + s_across) / u

    In the vertical plane (``cos_bank`` 1, the rest 0) these are the opening model's
    equations, to the bit; with bank and shear they are docs/steering.md's path-form
    equations written in the components (u, w). With no horizontal speed (a vertical dive,
    met only at a vertical deploy) the heading is held.
    """
    v_mps = math.sqrt(u_mps * u_mps + w_mps * w_mps)
    q_over_mv = rho_kgpm3 * v_mps * c.half_inverse_mass_per_kg  # q / (M v)
    lift_in_plane_m2 = lift_m2 * cos_bank
    du = q_over_mv * (lift_in_plane_m2 * w_mps - drag_m2 * u_mps) + shear_along
    dw = G0_MPS2 - q_over_mv * (drag_m2 * w_mps + lift_in_plane_m2 * u_mps)
    dpsi = 0.0
    if abs(u_mps) > 1e-12 * v_mps:
        dpsi = (q_over_mv * v_mps * lift_m2 * sin_bank + shear_across) / u_mps
    return du, dw, dpsi


def slopes_with_areas(drag_m2, lift_m2, u_mps, w_mps, rho_kgpm3, c):
    """:func:`slopes` from the drag and lift areas (m^2) and the air density (kg/m^3) there.

    The vertical-plane case of :func:`air_accelerations`: no bank, no shear.
    """
    du, dw, _ = air_accelerations(drag_m2, lift_m2, u_mps, w_mps, rho_kgpm3, c, 1.0, 0.0, 0.0, 0.0)
    return du, dw, -w_mps, u_mps


def aero_forces_n(stage, t_s, u_mps, w_mps, h_m, c):
    """Drag and lift on the system, N: ``(q (CA)_D, q (CA)_L)`` with q = rho v^2 / 2."""
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, c)
    q_pa = 0.5 * density_at_kgpm3(h_m) * (u_mps * u_mps + w_mps * w_mps)
    return q_pa * drag_m2, q_pa * lift_m2


def path_rates(u_mps, w_mps, du, dw):
    """Speed, its rate and the path angle's rate from the components: ``(v, dv/dt, dtheta/dt)``.

    v = |(u, w)| (theta = atan2(w, u)); dv/dt = (u du + w dw) / v is the acceleration along
    the path of Eq. 2, dtheta/dt = (u dw - w du) / v^2.
    """
    v2 = u_mps * u_mps + w_mps * w_mps
    v = math.sqrt(v2)
    return v, (u_mps * du + w_mps * dw) / v, (u_mps * dw - w_mps * du) / v2


def opening_force_n(accel_mps2, cos_theta, sin_theta, load_mass_kg):
    """Opening force F_k of the paper's Eq. 2, N, from the path acceleration dv/dt.

    F_k = m_w sqrt((a cos(theta))^2 + (g - a sin(theta))^2): the line tension that holds the
    load on the system's path.
    """
    horizontal = accel_mps2 * cos_theta
    vertical = G0_MPS2 - accel_mps2 * sin_theta
    return load_mass_kg * math.sqrt(horizontal * horizontal + vertical * vertical)


def force_from_slopes(u_mps, w_mps, k, c):
    """Path acceleration dv/dt (m/s^2) and opening force (N) from a state and its slopes."""
    v, accel, _ = path_rates(u_mps, w_mps, k[0], k[1])
    inverse_v = 1.0 / v
    return accel, opening_force_n(accel, u_mps * inverse_v, w_mps * inverse_v, c.load_mass_kg)


def state_force_n(stage, t_s, u_mps, w_mps, h_m, c):
    """Path acceleration dv/dt (m/s^2) and opening force (N) at a state: ``(a, F_k)``."""
    return force_from_slopes(u_mps, w_mps, slopes(stage, t_s, u_mps, w_mps, h_m, c), c)


def step_stage(t_s, c):
    """Stage whose law governs a step that starts at ``t_s`` (a step never crosses a kink).

    That of :func:`stage_at`, but for t_f2 itself: a step from t_f2 is the glide's.
    """
    if t_s >= c.t_f2_s:
        return FULLY_OPEN
    return stage_at(t_s, c)


def deployed_on_ground(h_m, w_mps, c):
    """True for a drop that starts at or below the ground heading down: it ends at t = 0."""
    return h_m <= c.ground_altitude_m and w_mps > 0.0


def reaches_ground(h_start_m, h_end_m, ground_m):
    """True for a step that goes down to or through the ground from at or above it.

    A drop deployed on the ground level or climbing starts on the ground: its first step down
    is its touchdown (at t = 0), not a flight below the ground.
    """
    return h_end_m <= ground_m <= h_start_m and h_end_m < h_start_m


def touchdown_fraction(h_start_m, h_end_m, ground_m):
    """Fraction of a step that ends below the ground at which h reaches it (h linear)."""
    return (h_start_m - ground_m) / (h_start_m - h_end_m)


def step_start(stage, t_s, u_mps, w_mps, h_m, c):
    """What a step needs at its start: the slopes :func:`slopes` there and the air density.

    Returns ``(k1, rho)``: the caller takes the force at the start from ``k1``, and
    :func:`rk4_step` the densities within the step from ``rho`` (one evaluation of the law per
    step, see :func:`~.atmosphere.density_near_kgpm3`).
    """
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, c)
    rho_kgpm3 = density_at_kgpm3(h_m)
    return slopes_with_areas(drag_m2, lift_m2, u_mps, w_mps, rho_kgpm3, c), rho_kgpm3


def rk4_step(stage, t_s, u, w, h, x, dt_s, c, k1, rho):
    """One classical Runge-Kutta step of :func:`slopes` from ``(t, u, w, h, x)``.

    ``k1`` and ``rho`` are the slope and the air density at the start (:func:`step_start`; the
    caller has them already, for the force there). The inflation law is evaluated once at
    the midpoint, for k2 and k3; the density at the three later points from ``rho`` by
    :func:`~.atmosphere.density_near_kgpm3`, equal to the law to rounding.
    """
    half = 0.5 * dt_s
    drag, lift = aero_areas_m2(stage, t_s + half, c)
    rho2 = density_near_kgpm3(h, rho, half * k1[2])
    k2 = slopes_with_areas(drag, lift, u + half * k1[0], w + half * k1[1], rho2, c)
    rho3 = density_near_kgpm3(h, rho, half * k2[2])
    k3 = slopes_with_areas(drag, lift, u + half * k2[0], w + half * k2[1], rho3, c)
    drag4, lift4 = aero_areas_m2(stage, t_s + dt_s, c)
    rho4 = density_near_kgpm3(h, rho, dt_s * k3[2])
    k4 = slopes_with_areas(drag4, lift4, u + dt_s * k3[0], w + dt_s * k3[1], rho4, c)
    sixth = dt_s / 6.0
    return (
        u + sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
        w + sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
        h + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
        x + sixth * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
    )


def rk4_step_to_ground(stage, t_s, u, w, h, x, dt_s, c, k1, rho):
    """One RK4 step, ended at touchdown if it crosses h = 0: ``(u, w, h, x, dt, landed)``.

    The touchdown is where h, taken as linear over the step, reaches 0; the step is taken
    again by RK4 to there and the altitude set to 0. The fixed-step engines (stepper, batch)
    both end a drop this way.
    """
    u1, w1, h1, x1 = rk4_step(stage, t_s, u, w, h, x, dt_s, c, k1, rho)
    if reaches_ground(h, h1, c.ground_altitude_m):
        dt_s = dt_s * touchdown_fraction(h, h1, c.ground_altitude_m)
        u1, w1, _, x1 = rk4_step(stage, t_s, u, w, h, x, dt_s, c, k1, rho)
        return u1, w1, c.ground_altitude_m, x1, dt_s, True
    return u1, w1, h1, x1, dt_s, False


def glide_rate_per_s(u_mps, w_mps, h_m, c):
    """Bound on the fastest rate of the fully open equations, 1/s (sets glide step counts).

    rho v ((CA)_D + (CA)_L) / M + 2 g / v: the aerodynamic and the gravity-turn rates.
    """
    v = max(math.sqrt(u_mps * u_mps + w_mps * w_mps), 1e-3)
    area_m2 = c.drag_area_full_m2 + c.lift_area_full_m2
    return density_at_kgpm3(h_m) * v * area_m2 / c.total_mass_kg + 2.0 * G0_MPS2 / v


def reefed_rate_per_s(u_mps, w_mps, h_m, c):
    """Bound on the fastest rate of the reefed stage's equations, 1/s (its step count).

    rho v r A / M + 2 g / v, as :func:`glide_rate_per_s` with the reefed drag area, no lift.
    """
    v = max(math.sqrt(u_mps * u_mps + w_mps * w_mps), 1e-3)
    return density_at_kgpm3(h_m) * v * c.drag_area_reefed_m2 / c.total_mass_kg + 2.0 * G0_MPS2 / v


class SnatchConstants(NamedTuple):
    """The line spring of the snatch at line stretch (docs/model.md; floats, for numba).

    ``speed_mps`` dv = 0 means no snatch. The spring acts between the load m_w and the pack
    m_s: ``reduced_mass_kg`` mu = m_w m_s / (m_w + m_s) (0 without a canopy mass).
    """

    speed_mps: float
    reduced_mass_kg: float
    stiffness_n_per_m: float
    damping_ratio: float

    @classmethod
    def from_inputs(cls, inputs) -> 'SnatchConstants':
        """The snatch of one validated :class:`OpeningInputs`."""
        return snatch_constants(inputs.row())


def snatch_constants(values):
    """The snatch's constants from a drop's inputs (as :func:`drop_constants`)."""
    load_kg = values[COLUMN.load_mass_kg]
    pack_kg = values[COLUMN.parafoil_mass_kg]
    reduced_kg = load_kg * pack_kg / (load_kg + pack_kg) if pack_kg > 0.0 else 0.0
    return SnatchConstants(
        values[COLUMN.snatch_speed_mps],
        reduced_kg,
        values[COLUMN.line_stiffness_n_per_m],
        values[COLUMN.line_damping_ratio],
    )


def snatch_phase(s):
    """The snatch's oscillation: ``(omega_d, alpha, sigma, amplitude_n)``.

    The line extension x(0) = 0, dx/dt(0) = dv of ``mu x'' = -(k x + c x')``, c = 2 zeta
    sqrt(k mu), is x = (dv / omega_d) e^(-sigma t) sin(omega_d t) with omega = sqrt(k / mu),
    sigma = zeta omega, omega_d = omega sqrt(1 - zeta^2); its tension is

        T = k x + c dx/dt = mu dv omega e^(-sigma t) (A sin(omega_d t) + 2 zeta cos(omega_d t))
          = amplitude e^(-sigma t) sin(omega_d t + alpha)

    with A = (1 - 2 zeta^2) / sqrt(1 - zeta^2), alpha = atan2(2 zeta, A) and amplitude =
    mu dv omega sqrt(A^2 + 4 zeta^2), while T > 0 (until the lines go slack).
    """
    omega = math.sqrt(s.stiffness_n_per_m / s.reduced_mass_kg)
    zeta = s.damping_ratio
    root = math.sqrt(1.0 - zeta * zeta)
    a = (1.0 - 2.0 * zeta * zeta) / root
    b = 2.0 * zeta
    amplitude = s.reduced_mass_kg * s.speed_mps * omega * math.sqrt(a * a + b * b)
    return omega * root, math.atan2(b, a), zeta * omega, amplitude


def snatch_summary(s):
    """Peak line tension of the snatch, its time and the snatch's duration: ``(T_max, t, t_s)``.

    The lines go slack where T returns to 0, omega_d t_s = pi - alpha; T peaks where
    d/dt (e^(-sigma t) sin(omega_d t + alpha)) = 0, omega_d t + alpha = acos(zeta), or at
    t = 0 when that comes before (heavy damping: T(0) = c dv). Undamped: T_max = dv sqrt(k mu)
    at (pi/2) sqrt(mu/k), t_s = pi sqrt(mu/k). ``(0, 0, 0)`` without a snatch.
    """
    if s.speed_mps <= 0.0:
        return 0.0, 0.0, 0.0
    omega_d, alpha, _, _ = snatch_phase(s)
    t_peak = max(math.acos(s.damping_ratio) - alpha, 0.0) / omega_d
    return snatch_tension_n(t_peak, s), t_peak, (math.pi - alpha) / omega_d


def snatch_tension_n(t_s, s):
    """Line tension of the snatch T(t), N: the closed form of :func:`snatch_phase`.

    0 without a snatch, before line stretch and once the lines have gone slack.
    """
    if s.speed_mps <= 0.0 or t_s < 0.0:
        return 0.0
    omega_d, alpha, sigma, amplitude = snatch_phase(s)
    phase = omega_d * t_s + alpha
    if phase >= math.pi:
        return 0.0
    return max(amplitude * math.exp(-sigma * t_s) * math.sin(phase), 0.0)


def glide_path_angle_rad(inputs) -> float:
    """Steady-glide path angle atan((CA)_D,s / (CA)_L,s), rad (check 3 of docs/model.md)."""
    return math.atan2(inputs.drag_area_full_m2, inputs.lift_area_full_m2)


#: The functions :mod:`.compiled` compiles, callees before callers.
#: Functions numba inlines into their callers (numba's ``inline='always'``): the one law of
#: motion, whose heading rate and bank terms the vertical-plane engines then drop as dead code
#: (called, it cost the batch 13 % of its drops/s; bench/bench_model.py).
INLINED = ('air_accelerations',)

COMPILED = (
    'nominal_diameter_m',
    'opening_times_s',
    'drop_constants',
    'has_reefed_stage',
    'disreef_pending',
    'disreef_constants',
    'stage_end_s',
    'initial_state',
    'stage_at',
    'clip_unit',
    'aero_areas_m2',
    'air_accelerations',
    'slopes_with_areas',
    'step_start',
    'slopes',
    'aero_forces_n',
    'path_rates',
    'opening_force_n',
    'force_from_slopes',
    'state_force_n',
    'step_stage',
    'deployed_on_ground',
    'reaches_ground',
    'touchdown_fraction',
    'rk4_step',
    'rk4_step_to_ground',
    'glide_rate_per_s',
    'reefed_rate_per_s',
    'snatch_constants',
    'snatch_phase',
    'snatch_tension_n',
    'snatch_summary',
)
