"""An independent reference for the opening model: plain fixed-step RK4, no parafoil_sim.

Written from the equations of the README's "The model" section (docs: opening_model), not
from the package's code: it imports nothing from ``parafoil_sim``, has its own atmosphere,
inflation law, Eq. 2, stage cutting and touchdown, and takes a plain ``{input name: float}``
dictionary. It is deliberately simple and slow (pure Python floats): its worth is that a
wrong law in the package cannot also be in here, and that its own error is measurable by
running it at ``dt`` and ``dt / 2`` (see :func:`simulate_pair`).

Each stage ``[0, t_f1]``, ``[t_f1, t_f2]``, ``[t_f2, t_f2 + glide]`` is cut into equal steps
of at most ``dt``, so the grid of ``dt`` is a subset of the grid of ``dt / 2`` and no step
crosses a kink. A step that ends below ground is shortened (bisection on the step length)
to end at ``h = 0``, which ends the drop.
"""

import bisect
from dataclasses import dataclass
import itertools
import math

# --- Atmosphere: the 1976 U.S. Standard Atmosphere, two layers, by the spec's formulas ---
G = 9.80665  # m/s^2, standard gravity
R = 287.05287  # J/(kg K), specific gas constant of air
T_SEA = 288.15  # K
P_SEA = 101325.0  # Pa
LAPSE = 0.0065  # K/m, troposphere
H_TROPOPAUSE = 11000.0  # m
T_STRAT = T_SEA - LAPSE * H_TROPOPAUSE  # 216.65 K, isothermal above 11 km


def temperature(h):
    """Air temperature, K."""
    return T_SEA - LAPSE * h if h < H_TROPOPAUSE else T_STRAT


def pressure(h):
    """Static pressure, Pa: the troposphere power law, then the isothermal exponential."""
    if h < H_TROPOPAUSE:
        return P_SEA * (temperature(h) / T_SEA) ** (G / (R * LAPSE))
    p_11 = P_SEA * (T_STRAT / T_SEA) ** (G / (R * LAPSE))
    return p_11 * math.exp(-G * (h - H_TROPOPAUSE) / (R * T_STRAT))


def density(h):
    """Air density, kg/m^3, from the ideal gas law rho = p / (R T)."""
    return pressure(h) / (R * temperature(h))


# --- Inputs: the defaults of the spec's input table (the paper's validation case) ---
DEFAULTS = {
    'load_mass_kg': 200.0,
    'parafoil_mass_kg': 0.0,
    'canopy_area_m2': 60.0,
    'deploy_speed_mps': 40.0,
    'deploy_altitude_m': 530.0,
    'deploy_angle_deg': 3.0,
    'drag_area_initial_ratio': 0.2 / 60.0,
    'drag_area_spread_ratio': 48.0 / 60.0,
    'drag_area_full_ratio': 12.6 / 60.0,
    'lift_area_full_ratio': 34.8 / 60.0,
    'lambda_initial': 5.0,
    'lambda_filling': 1.8,
    'inflation_exponent': 1.0,
}

INITIAL, FILLING, OPEN = 0, 1, 2


class Drop:
    """The constants of one drop, from a dictionary of input overrides."""

    def __init__(self, values):
        unknown = set(values) - set(DEFAULTS)
        if unknown:
            raise KeyError(f'unknown inputs {sorted(unknown)}')
        p = {**DEFAULTS, **{k: float(v) for k, v in values.items()}}
        self.p = p
        area = p['canopy_area_m2']
        self.m_w = p['load_mass_kg']
        self.m = p['load_mass_kg'] + p['parafoil_mass_kg']
        self.cd1 = p['drag_area_initial_ratio'] * area
        self.cd2 = p['drag_area_spread_ratio'] * area
        self.cds = p['drag_area_full_ratio'] * area
        self.cls = p['lift_area_full_ratio'] * area
        self.n = p['inflation_exponent']
        d0 = math.sqrt(4.0 * area / math.pi)
        v_k = p['deploy_speed_mps']
        self.t_f1 = p['lambda_initial'] * d0 / v_k
        self.t_f2 = self.t_f1 + p['lambda_filling'] * d0 / v_k
        self.y0 = (v_k, math.radians(p['deploy_angle_deg']), p['deploy_altitude_m'], 0.0)

    #: The stages, in the order flown.
    stages = (INITIAL, FILLING, OPEN)

    def span(self, stage, glide_s):
        """(t_start, t_end) of a stage."""
        return {
            INITIAL: (0.0, self.t_f1),
            FILLING: (self.t_f1, self.t_f2),
            OPEN: (self.t_f2, self.t_f2 + glide_s),
        }[stage]

    def areas(self, stage, t):
        """(CA)_D and (CA)_L, m^2, at time t of the given stage (Eqs. 3 to 6)."""
        if stage == INITIAL:
            s = t / self.t_f1
            return self.cd1 + (self.cd2 - self.cd1) * s**self.n, 0.0
        if stage == FILLING:
            s = (t - self.t_f1) / (self.t_f2 - self.t_f1)
            return self.cd2 + (self.cds - self.cd2) * s, self.cls * s
        return self.cds, self.cls

    def rates(self, stage, t, y):
        """(dv/dt, dtheta/dt, dh/dt, dx/dt) of the state y = (v, theta, h, x)."""
        v, theta, h, _ = y
        cd, cl = self.areas(stage, t)
        q = 0.5 * density(h) * v * v
        drag = q * cd
        lift = q * cl
        dv = G * math.sin(theta) - drag / self.m
        dtheta = (G * math.cos(theta) - lift / self.m) / v
        return dv, dtheta, -v * math.sin(theta), v * math.cos(theta)

    def force(self, stage, t, y):
        """Opening force F_k of Eq. 2, N."""
        a = self.rates(stage, t, y)[0]
        theta = y[1]
        return self.m_w * math.hypot(a * math.cos(theta), G - a * math.sin(theta))

    def rk4(self, stage, t, y, dt):
        """One classical Runge-Kutta step of length dt from (t, y)."""
        k1 = self.rates(stage, t, y)
        k2 = self.rates(stage, t + dt / 2, [y[i] + dt / 2 * k1[i] for i in range(4)])
        k3 = self.rates(stage, t + dt / 2, [y[i] + dt / 2 * k2[i] for i in range(4)])
        k4 = self.rates(stage, t + dt, [y[i] + dt * k3[i] for i in range(4)])
        return [y[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]


@dataclass
class Trajectory:
    """The oracle's solution: parallel lists, one entry per grid point (kinks included).

    A kink time appears twice, once as the end of a stage and once as the start of the next.
    """

    drop: Drop
    dt: float
    t: list
    y: list
    stage: list
    force: list
    landed: bool

    def peak(self, stages=None):
        """(F_max, t_peak, v_at_peak): the largest force, refined between grid points.

        Around the largest grid value (within its stage), the force along the RK4 step from
        the previous grid point is maximised by golden-section search on the step length.
        ``stages``: only the grid points of those stages (None: all; no point: None).
        """
        points = [k for k in range(len(self.force)) if stages is None or self.stage[k] in stages]
        if not points:
            return None
        i = max(points, key=self.force.__getitem__)
        best = (self.force[i], self.t[i], self.y[i][0])
        for j in (i - 1, i):  # the step before and the step after the largest grid value
            if j < 0 or j + 1 >= len(self.t) or self.stage[j] != self.stage[j + 1]:
                continue
            stage, t0, y0, length = self.stage[j], self.t[j], self.y[j], self.t[j + 1] - self.t[j]

            def f(tau, stage=stage, t0=t0, y0=y0):
                return self.drop.force(stage, t0 + tau, self.drop.rk4(stage, t0, y0, tau))

            lo, hi = 0.0, length
            golden = (math.sqrt(5.0) - 1.0) / 2.0
            for _ in range(80):
                a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
                if f(a) < f(b):
                    lo = a
                else:
                    hi = b
            tau = 0.5 * (lo + hi)
            if f(tau) > best[0]:
                y = self.drop.rk4(stage, t0, y0, tau)
                best = (f(tau), t0 + tau, y[0])
        return best

    def at(self, t):
        """(state, force) at any time t of the window: one RK4 step from the grid point before.

        At a kink time this is the start of the later stage; past the end, the last point.
        """
        j = bisect.bisect_right(self.t, t) - 1
        if j < 0:
            raise ValueError(f'time {t} before line stretch')
        if j == len(self.t) - 1 or t == self.t[j]:
            return self.y[j], self.force[j]
        stage = self.stage[j]
        y = self.drop.rk4(stage, self.t[j], self.y[j], t - self.t[j])
        return y, self.drop.force(stage, t, y)


def simulate(values, dt, glide_s=10.0, refine=1):
    """Integrate one drop with fixed RK4 steps in every stage.

    A stage of length L gets ``refine * ceil(L / dt)`` equal steps: at most ``dt`` seconds
    each, and with ``refine = 2`` exactly twice as many as with ``refine = 1``. Values with a
    reefed stage (``reefing_drag_area_ratio`` > 0) fly :class:`ReefedDrop`'s five stages.
    """
    d = ReefedDrop(values) if values.get('reefing_drag_area_ratio', 0.0) > 0.0 else Drop(values)
    t, y = 0.0, list(d.y0)
    ts, ys, stages, forces = [t], [y], [INITIAL], [d.force(INITIAL, t, y)]
    if y[2] <= 0.0 and math.sin(y[1]) > 0.0:  # on the ground, heading down: nothing to fly
        return Trajectory(d, dt, ts, ys, stages, forces, True)
    for stage in d.stages:
        if stage == DISREEF:  # the times of the disreef and the filling: speed at disreef
            d.disreef(y[0])
        t_start, t_end = d.span(stage, glide_s)
        if t_end <= t_start:
            continue
        steps = refine * math.ceil((t_end - t_start) / dt - 1e-9)
        if stage != INITIAL:  # the stage begins where the last one ended, under its own law
            ts.append(t_start)
            ys.append(y)
            stages.append(stage)
            forces.append(d.force(stage, t_start, y))
        for k in range(steps):
            t0 = t_start + (t_end - t_start) * k / steps
            t1 = t_end if k == steps - 1 else t_start + (t_end - t_start) * (k + 1) / steps
            y_next = d.rk4(stage, t0, y, t1 - t0)
            if y_next[2] <= 0.0 < y[2]:  # touchdown inside this step: find h = 0
                lo, hi = 0.0, t1 - t0
                for _ in range(100):
                    mid = 0.5 * (lo + hi)
                    if d.rk4(stage, t0, y, mid)[2] > 0.0:
                        lo = mid
                    else:
                        hi = mid
                y_land = d.rk4(stage, t0, y, hi)
                ts.append(t0 + hi)
                ys.append(y_land)
                stages.append(stage)
                forces.append(d.force(stage, t0 + hi, y_land))
                return Trajectory(d, dt, ts, ys, stages, forces, True)
            t, y = t1, y_next
            ts.append(t)
            ys.append(y)
            stages.append(stage)
            forces.append(d.force(stage, t, y))
    return Trajectory(d, dt, ts, ys, stages, forces, False)


# --- The reefed stage (the spec's opening_stages.md) ---
#
# A reefing line holds the canopy at r A from t_f1 to t_r1 = t_f1 + t_r; the disreef
# inflation opens it from r A to (CA)_D,2 by the initial law's power in lambda_d D_0 / v(t_r1),
# then the paper's filling in lambda_2 D_0 / v(t_r1): the speed at disreef, known only when
# the flight gets there (:meth:`ReefedDrop.disreef`, called by :func:`simulate`).

REEFED, DISREEF = 3, 4

#: The reefed stage's inputs, with the spec's defaults (r = t_r = 0: no reefed stage).
REEFED_DEFAULTS = {
    'reefing_drag_area_ratio': 0.0,
    'reefing_duration_s': 0.0,
    'lambda_disreef': 5.0,
}


class ReefedDrop(Drop):
    """A drop with a reefed stage, from a dictionary of input overrides."""

    stages = (INITIAL, REEFED, DISREEF, FILLING, OPEN)

    def __init__(self, values):
        super().__init__({k: v for k, v in values.items() if k in DEFAULTS})
        reefing = {**REEFED_DEFAULTS, **{k: float(v) for k, v in values.items()
                                         if k not in DEFAULTS}}  # fmt: skip
        unknown = set(reefing) - set(REEFED_DEFAULTS)
        if unknown:
            raise KeyError(f'unknown inputs {sorted(unknown)}')
        area = self.p['canopy_area_m2']
        self.cdr = reefing['reefing_drag_area_ratio'] * area
        self.t_r1 = self.t_f1 + reefing['reefing_duration_s']
        d0 = math.sqrt(4.0 * area / math.pi)
        self.disreef_length = reefing['lambda_disreef'] * d0
        self.filling_length = self.p['lambda_filling'] * d0
        self.t_d = self.t_f2 = None  # until disreef
        self.v_disreef = None

    def disreef(self, v):
        """The disreef and filling times from the speed at disreef v(t_r1), m/s."""
        self.v_disreef = v
        self.t_d = self.t_r1 + self.disreef_length / v
        self.t_f2 = self.t_d + self.filling_length / v

    def span(self, stage, glide_s):
        if stage == INITIAL:
            return 0.0, self.t_f1
        if stage == REEFED:
            return self.t_f1, self.t_r1
        if stage == DISREEF:
            return self.t_r1, self.t_d
        if stage == FILLING:
            return self.t_d, self.t_f2
        return self.t_f2, self.t_f2 + glide_s

    def areas(self, stage, t):
        """(CA)_D and (CA)_L, m^2: the spec's four-part law, then the open canopy."""
        if stage == INITIAL:
            s = t / self.t_f1
            return self.cd1 + (self.cdr - self.cd1) * s**self.n, 0.0
        if stage == REEFED:
            return self.cdr, 0.0
        if stage == DISREEF:
            s = (t - self.t_r1) / (self.t_d - self.t_r1)
            return self.cdr + (self.cd2 - self.cdr) * s**self.n, 0.0
        if stage == FILLING:
            s = (t - self.t_d) / (self.t_f2 - self.t_d)
            return self.cd2 + (self.cds - self.cd2) * s, self.cls * s
        return self.cds, self.cls


def reefed(values, dt=1e-3, glide_s=0.5):
    """A reefed drop's peaks: ``{'peak': (F, t), 'reefed': (F, t), 'disreef': (F, t) or None}``.

    From :func:`simulate` at ``dt``: the largest force over the drop, over the initial
    inflation and the reefed stage, and over the disreef inflation and the filling, each
    refined by :meth:`Trajectory.peak`; also ``'t_f2'`` (None if the drop lands before
    disreef) and the trajectory.
    """
    trajectory = simulate(values, dt, glide_s)
    out = {'trajectory': trajectory, 't_f2': trajectory.drop.t_f2}
    for name, stages in (('peak', None), ('reefed', (INITIAL, REEFED)),
                         ('disreef', (DISREEF, FILLING))):  # fmt: skip
        found = trajectory.peak(stages)
        out[name] = None if found is None else found[:2]
    return out


def simulate_pair(values, dt, glide_s=10.0):
    """The oracle at ``dt`` and at ``dt / 2``: (coarse, fine).

    Every grid point of the coarse run is a grid point of the fine run (equal steps per
    stage, twice as many), so their difference at common points estimates the fine run's
    error: for a method of order p >= 1 it is at least (2^p - 1) times that error.
    """
    return simulate(values, dt, glide_s), simulate(values, dt, glide_s, refine=2)


# --- The snatch at line stretch (the spec's opening_stages.md) ---
#
# The lines come taut between the load m_w and the canopy pack m_s, the load faster by dv:
# the line extension x (x(0) = 0, dx/dt(0) = dv) of the two masses' relative motion,
# mu d2x/dt2 = -T with T = max(0, k x + c dx/dt), mu = m_w m_s / (m_w + m_s) and
# c = 2 zeta sqrt(k mu), integrated here by fixed-step RK4 until T returns to 0 (no closed
# form). The snatch is internal to the system: the trajectory is the one of simulate(), and
# the line force at the load is F_k + T.

#: The snatch's inputs, with the spec's defaults (dv = 0: no snatch).
SNATCH_DEFAULTS = {
    'snatch_speed_mps': 0.0,
    'line_stiffness_n_per_m': 1e6,
    'line_damping_ratio': 0.1,
}


class Snatch:
    """The line spring of one drop's snatch, from a dictionary of input overrides."""

    def __init__(self, values):
        p = {**DEFAULTS, **SNATCH_DEFAULTS, **{k: float(v) for k, v in values.items()}}
        m_w, m_s = p['load_mass_kg'], p['parafoil_mass_kg']
        self.dv = p['snatch_speed_mps']
        self.mu = m_w * m_s / (m_w + m_s)
        self.k = p['line_stiffness_n_per_m']
        self.c = 2.0 * p['line_damping_ratio'] * math.sqrt(self.k * self.mu)

    def tension(self, z):
        """T = max(0, k x + c dx/dt) of the state z = (x, dx/dt), N."""
        return max(0.0, self.k * z[0] + self.c * z[1])

    def rk4(self, z, dt):
        """One RK4 step of (dx/dt, d2x/dt2 = -T / mu)."""

        def f(z):
            return z[1], -self.tension(z) / self.mu

        k1 = f(z)
        k2 = f((z[0] + dt / 2 * k1[0], z[1] + dt / 2 * k1[1]))
        k3 = f((z[0] + dt / 2 * k2[0], z[1] + dt / 2 * k2[1]))
        k4 = f((z[0] + dt * k3[0], z[1] + dt * k3[1]))
        return (
            z[0] + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            z[1] + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
        )

    def solve(self, dt):
        """The tension from line stretch to slack on a grid of ``dt``: (times, states, t_s).

        The step in which T falls to 0 is cut there by bisection on its length.
        """
        ts, zs = [0.0], [(0.0, self.dv)]
        while True:
            z = self.rk4(zs[-1], dt)
            if self.k * z[0] + self.c * z[1] <= 0.0:
                lo, hi = 0.0, dt
                for _ in range(100):
                    mid = 0.5 * (lo + hi)
                    z_mid = self.rk4(zs[-1], mid)
                    if self.k * z_mid[0] + self.c * z_mid[1] > 0.0:
                        lo = mid
                    else:
                        hi = mid
                return ts, zs, ts[-1] + hi
            ts.append(ts[-1] + dt)
            zs.append(z)

    def at(self, solution, t):
        """T at time t of a solution of :meth:`solve` (0 once slack)."""
        ts, zs, t_s = solution
        if t >= t_s:
            return 0.0
        j = min(int(t / (ts[1] - ts[0])), len(ts) - 1) if len(ts) > 1 else 0
        while j > 0 and ts[j] > t:
            j -= 1
        return self.tension(self.rk4(zs[j], t - ts[j]))


def _golden_max(f, lo, hi, iterations=80):
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(iterations):
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        if f(a) < f(b):
            lo = a
        else:
            hi = b
    return 0.5 * (lo + hi)


def snatch(values, steps=20000, dt_drop=1e-3, glide_s=10.0):
    """The snatch of one drop: ``(T_max, t_of_T_max, t_s, peak_line_force, t_line)``.

    The tension is integrated on ``dt = t_s / steps`` (a first pass at 1e-4 of the undamped
    period finds t_s), its peak refined by golden section on the step from the largest
    grid point's neighbour. The line force F_k + T is searched on the same grid over
    [0, t_s] with F_k from :func:`simulate` at ``dt_drop`` (one RK4 step from the grid point
    before, :meth:`Trajectory.at`), refined the same way, and compared with the drop's peak.
    """
    s = Snatch(values)
    rough = s.solve(1e-4 * 2.0 * math.pi * math.sqrt(s.mu / s.k))
    dt = rough[2] / steps
    solution = s.solve(dt)
    ts, zs, t_s = solution
    i = max(range(len(ts)), key=lambda j: s.tension(zs[j]))
    lo, hi = ts[max(i - 1, 0)], min(ts[min(i + 1, len(ts) - 1)], t_s)
    t_peak = _golden_max(lambda t: s.at(solution, t), lo, hi)
    if s.at(solution, t_peak) < s.tension(zs[i]):
        t_peak = ts[i]
    drop = simulate({k: v for k, v in values.items() if k in DEFAULTS}, dt_drop, glide_s)

    def line(t):
        return drop.at(t)[1] + s.at(solution, t)

    j = max(range(len(ts)), key=lambda m: line(ts[m]))
    lo, hi = ts[max(j - 1, 0)], min(ts[min(j + 1, len(ts) - 1)], t_s)
    t_line = _golden_max(line, lo, hi)
    if line(t_line) < line(ts[j]):
        t_line = ts[j]
    f_peak, t_drop, _ = drop.peak()
    if f_peak > line(t_line):
        return s.at(solution, t_peak), t_peak, t_s, f_peak, t_drop
    return s.at(solution, t_peak), t_peak, t_s, line(t_line), t_line


# --- The guided descent (the spec's guided_descent.md), solved by scipy's solve_ivp ---
#
# A second, independent reference for the three-dimensional flight: heading, bank with its
# first-order lag, brakes on the glide areas, the shear term of a wind profile, touchdown at
# ground_altitude_m and the ENU ground position. It shares nothing with the package (nor
# with the RK4 oracle above, except the atmosphere and the inflation law of this file) and
# integrates each smooth piece with Dormand-Prince 8(5,3) at rtol 1e-12: the pieces are cut
# at t_f1, t_f2, every brake change after t_f2, and every altitude row of a wind profile
# (where the shear jumps), and the drop ends at touchdown, found as a root on the dense output.

#: The inputs of the guided descent beside those of :data:`DEFAULTS`, with the spec's defaults.
GUIDED_DEFAULTS = {
    'max_bank_deg': 20.0,
    'bank_time_constant_s': 1.0,
    'brake_drag_gain': 1.0,
    'brake_lift_gain': 0.4,
    'ground_altitude_m': 0.0,
    'track_heading_deg': 0.0,
    'wind_east_mps': 0.0,
    'wind_north_mps': 0.0,
}
GUIDED_RTOL = 1e-12
#: Absolute tolerances of (v, theta, psi, h, E, N, phi): m/s, rad, rad, m, m, m, rad.
GUIDED_ATOL = (1e-10, 1e-13, 1e-13, 1e-9, 1e-9, 1e-9, 1e-13)
V, THETA, PSI, H, EAST, NORTH, PHI = range(7)


class WindProfile:
    """The horizontal wind by altitude: linear between rows, constant beyond the ends."""

    def __init__(self, altitudes_m, east_mps, north_mps):
        if not (len(altitudes_m) == len(east_mps) == len(north_mps) >= 1):
            raise ValueError('a profile needs three arrays of one length, at least one row')
        if any(b <= a for a, b in itertools.pairwise(altitudes_m)):
            raise ValueError('profile altitudes must increase strictly')
        self.h = [float(x) for x in altitudes_m]
        self.e = [float(x) for x in east_mps]
        self.n = [float(x) for x in north_mps]

    @classmethod
    def constant(cls, east_mps, north_mps):
        """A one-row profile: the constant wind."""
        return cls([0.0], [east_mps], [north_mps])

    def layer(self, h, climbing):
        """Index of the layer at h: -1 below the first row, j between rows j and j + 1; at a
        row, the layer the load moves into."""
        if climbing:
            return bisect.bisect_right(self.h, h) - 1
        return bisect.bisect_left(self.h, h) - 1

    def at(self, h, layer=None):
        """(w_E, w_N, dw_E/dh, dw_N/dh) at altitude h, by the law of ``layer`` (extended past
        its rows; by default the layer that holds h)."""
        hs = self.h
        j = bisect.bisect_right(hs, h) - 1 if layer is None else layer
        if j < 0 or len(hs) == 1:
            return self.e[0], self.n[0], 0.0, 0.0
        if j >= len(hs) - 1:
            return self.e[-1], self.n[-1], 0.0, 0.0
        span = hs[j + 1] - hs[j]
        de = (self.e[j + 1] - self.e[j]) / span
        dn = (self.n[j + 1] - self.n[j]) / span
        return self.e[j] + de * (h - hs[j]), self.n[j] + dn * (h - hs[j]), de, dn


class BrakeSchedule:
    """Commanded brakes ``(left, right)`` by time: each row holds until the next; 0 before."""

    def __init__(self, rows=()):
        self.rows = sorted((float(t), float(left), float(right)) for t, left, right in rows)

    def command(self, t):
        """(left, right) commanded at time t."""
        j = bisect.bisect_right([r[0] for r in self.rows], t) - 1
        return (0.0, 0.0) if j < 0 else self.rows[j][1:]


class GuidedDrop:
    """The constants of one guided drop: the opening's :class:`Drop` plus brakes and wind."""

    def __init__(self, values, brakes=(), profile=None):
        guided = {k: float(v) for k, v in values.items() if k in GUIDED_DEFAULTS}
        self.g = {**GUIDED_DEFAULTS, **guided}
        self.drop = Drop({k: v for k, v in values.items() if k not in GUIDED_DEFAULTS})
        self.brakes = brakes if isinstance(brakes, BrakeSchedule) else BrakeSchedule(brakes)
        self.wind = profile or WindProfile.constant(
            self.g['wind_east_mps'], self.g['wind_north_mps']
        )
        d = self.drop
        v_k, theta_k, h_k, _ = d.y0
        self.y0 = [v_k, theta_k, math.radians(self.g['track_heading_deg']), h_k, 0.0, 0.0, 0.0]

    def command(self, t):
        """(phi_cmd in rad, delta_s) in effect at t: zero before full opening (t_f2)."""
        if t < self.drop.t_f2:
            return 0.0, 0.0
        left, right = self.brakes.command(t)
        return math.radians(self.g['max_bank_deg']) * (right - left), 0.5 * (left + right)

    def areas(self, stage, t):
        """Drag and lift areas, m^2: the opening's law, the glide's scaled by the brakes."""
        cd, cl = self.drop.areas(stage, t)
        if stage != OPEN:
            return cd, cl
        _, delta_s = self.command(t)
        return (
            cd * (1.0 + self.g['brake_drag_gain'] * delta_s),
            cl * (1.0 + self.g['brake_lift_gain'] * delta_s),
        )

    def rates(self, stage, t, y, layer=None):
        """The spec's right-hand side for y = (v, theta, psi, h, E, N, phi); ``layer``: the
        wind profile's layer that holds over the piece (default: the one at h)."""
        v, theta, psi, h, _, _, phi = y
        cd, cl = self.areas(stage, t)
        q = 0.5 * density(h) * v * v
        drag, lift = q * cd / self.drop.m, q * cl / self.drop.m
        w_e, w_n, dwe_dh, dwn_dh = self.wind.at(h, layer)
        dh = -v * math.sin(theta)
        s_e, s_n = -dwe_dh * dh, -dwn_dh * dh  # the shear term
        along = s_e * math.sin(psi) + s_n * math.cos(psi)
        dv = G * math.sin(theta) - drag + math.cos(theta) * along
        dtheta = (G * math.cos(theta) - lift * math.cos(phi) - math.sin(theta) * along) / v
        cos_theta = math.cos(theta)
        if abs(cos_theta) < 1e-12:  # a vertical dive: the heading is held
            dpsi = 0.0
        else:
            dpsi = (lift * math.sin(phi) + s_e * math.cos(psi) - s_n * math.sin(psi)) / (
                v * cos_theta
            )
        de = v * cos_theta * math.sin(psi) + w_e
        dn = v * cos_theta * math.cos(psi) + w_n
        if stage == OPEN:
            phi_cmd, _ = self.command(t)
            dphi = (phi_cmd - phi) / self.g['bank_time_constant_s']
        else:
            dphi = 0.0
        return [dv, dtheta, dpsi, dh, de, dn, dphi]

    def accelerations(self, stage, t, y):
        """Aerodynamic force over mass, (drag/M, lift/M), m/s^2, at a state."""
        cd, cl = self.areas(stage, t)
        q = 0.5 * density(y[H]) * y[V] ** 2
        return q * cd / self.drop.m, q * cl / self.drop.m


@dataclass
class GuidedPiece:
    """One smooth piece of the solution: a stage, its span and solve_ivp's dense output."""

    stage: int
    t0: float
    t1: float
    sol: object


@dataclass
class GuidedTrajectory:
    """The guided oracle's solution: dense pieces, in time order, and how it ended."""

    drop: GuidedDrop
    pieces: list
    landed: bool

    @property
    def end_s(self):
        """Time the drop ended (touchdown or the end of the glide), s."""
        return self.pieces[-1].t1

    def _piece(self, t):
        for piece in self.pieces:
            if t <= piece.t1:
                return piece
        return self.pieces[-1]

    def state(self, t):
        """State (v, theta, psi, h, E, N, phi) at time t (a kink belongs to the earlier piece)."""
        piece = self._piece(t)
        if piece.sol is None:
            return list(self.drop.y0)
        return [float(x) for x in piece.sol(min(max(t, piece.t0), piece.t1))]

    def rates(self, t):
        """The right-hand side at time t (of the piece that holds t)."""
        piece = self._piece(t)
        return self.drop.rates(piece.stage, t, self.state(t))

    def stage(self, t):
        """Stage of the piece that holds t."""
        return self._piece(t).stage

    def final(self):
        """State at the end of the drop."""
        return self.state(self.end_s)


def simulate_guided(values, brakes=(), profile=None, glide_s=10.0, rtol=GUIDED_RTOL):
    """Solve one guided drop from line stretch to touchdown or ``t_f2 + glide_s``.

    ``values``: input overrides (the opening's and :data:`GUIDED_DEFAULTS`' names);
    ``brakes``: rows ``(time_s, left, right)``; ``profile``: a :class:`WindProfile` or None
    (then the constant wind of ``wind_east_mps``, ``wind_north_mps``).
    """
    from scipy.integrate import solve_ivp

    gd = GuidedDrop(values, brakes, profile)
    d = gd.drop
    ground = gd.g['ground_altitude_m']
    y = list(gd.y0)
    end = d.t_f2 + glide_s
    if y[H] <= ground and math.sin(y[THETA]) > 0.0:
        return GuidedTrajectory(gd, [GuidedPiece(INITIAL, 0.0, 0.0, None)], True)
    cuts = sorted({t for t, _, _ in gd.brakes.rows if d.t_f2 < t < end})
    spans = [(INITIAL, 0.0, d.t_f1), (FILLING, d.t_f1, d.t_f2)]
    edges = [d.t_f2, *cuts, end]
    spans += [(OPEN, a, b) for a, b in itertools.pairwise(edges)]
    rows = gd.wind.h if len(gd.wind.h) > 1 else []
    pieces = []
    for stage, t0, t1 in spans:
        skip = None  # the profile row the last piece ended on (its event is zero at the start)
        while t0 < t1:

            def ground_event(t, yy):
                return yy[H] - ground

            ground_event.terminal = True
            ground_event.direction = -1
            events = [ground_event]
            for k, row in enumerate(rows):
                if k == skip:
                    continue

                def row_event(t, yy, row=row):
                    return yy[H] - row

                row_event.terminal = True
                events.append(row_event)
            layer = gd.wind.layer(y[H], math.sin(y[THETA]) < 0.0)
            sol = solve_ivp(
                lambda t, yy, stage=stage, layer=layer: gd.rates(stage, t, yy, layer),
                (t0, t1),
                y,
                method='DOP853',
                rtol=rtol,
                atol=GUIDED_ATOL,
                dense_output=True,
                events=events,
            )
            if not sol.success:
                raise RuntimeError(f'oracle: solve_ivp failed: {sol.message}')
            t_end = float(sol.t[-1])
            pieces.append(GuidedPiece(stage, t0, t_end, sol.sol))
            y = [float(x) for x in sol.y[:, -1]]
            if sol.status == 1:  # an event ended the piece
                if len(sol.t_events[0]):
                    y[H] = ground
                    return GuidedTrajectory(gd, pieces, True)
                fired = next(i for i in range(1, len(events)) if len(sol.t_events[i]))
                active = [k for k in range(len(rows)) if k != skip]
                skip = active[fired - 1]
                y[H] = rows[skip]
            t0 = t_end
    return GuidedTrajectory(gd, pieces, False)
