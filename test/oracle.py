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

    def peak(self):
        """(F_max, t_peak, v_at_peak): the largest force, refined between grid points.

        Around the largest grid value (within its stage), the force along the RK4 step from
        the previous grid point is maximised by golden-section search on the step length.
        """
        i = max(range(len(self.force)), key=self.force.__getitem__)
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
    each, and with ``refine = 2`` exactly twice as many as with ``refine = 1``.
    """
    d = Drop(values)
    t, y = 0.0, list(d.y0)
    ts, ys, stages, forces = [t], [y], [INITIAL], [d.force(INITIAL, t, y)]
    if y[2] <= 0.0 and math.sin(y[1]) > 0.0:  # on the ground, heading down: nothing to fly
        return Trajectory(d, dt, ts, ys, stages, forces, True)
    for stage, t_start, t_end in (
        (INITIAL, 0.0, d.t_f1),
        (FILLING, d.t_f1, d.t_f2),
        (OPEN, d.t_f2, d.t_f2 + glide_s),
    ):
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


def simulate_pair(values, dt, glide_s=10.0):
    """The oracle at ``dt`` and at ``dt / 2``: (coarse, fine).

    Every grid point of the coarse run is a grid point of the fine run (equal steps per
    stage, twice as many), so their difference at common points estimates the fine run's
    error: for a method of order p >= 1 it is at least (2^p - 1) times that error.
    """
    return simulate(values, dt, glide_s), simulate(values, dt, glide_s, refine=2)
