"""Pflanz's hand method for the opening load, beside the full model.

Pflanz's method (Pflanz 1942; as given in Knacke, *Parachute Recovery Systems Design
Manual*, 1992, chapter 5, with the opening-force reduction factor X_1) estimates the peak
opening force of a canopy whose drag area grows in time,
for a system that flies horizontally at constant density with gravity left out, so that
only drag decelerates it::

    M dv/dt = -rho v^2 S(t) / 2,   S(t) = S_1 + (S_2 - S_1) (t / t_f)^n,   0 <= t <= t_f

with ``S = (CA)_D`` the drag area, ``S_2`` the spread drag area at the end of the stage
``t_f`` (here the model's ``(CA)_D,2`` and ``t_f1``) and ``S_1`` the drag area at line
stretch. This equation has an exact solution: ``d(1/v)/dt = rho S(t) / (2 M)``, so with
``tau = t / t_f``, ``s_1 = S_1 / S_2`` and the **ballistic parameter**::

    A = 2 M / (rho S_2 v_k t_f)

(Knacke's definition, there written with the weight W = M g,
``A = 2 W / (rho g (C_D S)_p v_s t_f)``: the same number, twice the system mass over the
mass of air the spread canopy sweeps in t_f at the deploy speed. Other texts fold constants
or the filling distance into their ballistic parameter; compare tables only after checking
which one they use)::

    v_k / v(tau) = 1 + (s_1 tau + (1 - s_1) tau^(n+1) / (n+1)) / A

and the force over the dynamic pressure at deploy times the spread drag area, the
**opening-load factor**, is::

    X(tau) = F / (q_k S_2) = (s_1 + (1 - s_1) tau^n) (v / v_k)^2,      X_1 = max X(tau).

For ``s_1 = 0`` the maximum is at ``tau^(n+1) = n (n+1) A / (n+2)`` when that is below 1,
else at ``tau = 1``; the function :func:`pflanz_x1` maximises ``X`` numerically for any
``s_1``, on nested grids (the tests check it against that closed form and against the model
with gravity off).
The Pflanz peak force is ``X_1 q_k S_2`` with ``q_k = rho(h_k) v_k^2 / 2``.

Pure: numpy only (scipy.optimize would cost ``simulate_opening`` 0.35 s of import), no ROS,
nothing from the model but its inputs and the atmosphere.
"""

from dataclasses import dataclass
import math

import numpy as np

from ..model.atmosphere import density_kgpm3
from ..model.parameters import OpeningInputs

_GRID_POINTS = 2049
#: Nested grids after the first: each spans the two cells around the last one's maximum, so
#: the bracket shrinks 1024-fold a round and is 1e-12 of t_f wide after four.
_REFINEMENTS = 4


@dataclass(frozen=True)
class PflanzEstimate:
    """Pflanz's opening-load estimate for one drop.

    Attributes
    ----------
    x1
        Opening-load factor X_1 = F_max / (q_k (CA)_D,2), 1.
    ballistic_parameter
        A = 2 M / (rho (CA)_D,2 v_k t_f1), 1.
    peak_force_n
        X_1 q_k (CA)_D,2, N.
    peak_time_s
        Time of that peak, s (t_f1 times the maximising tau).
    """

    x1: float
    ballistic_parameter: float
    peak_force_n: float
    peak_time_s: float

    def as_dict(self) -> dict[str, float]:
        """The figures under the names of ``simulate_opening --json``."""
        return {
            'pflanz_x1': self.x1,
            'ballistic_parameter': self.ballistic_parameter,
            'pflanz_peak_force_n': self.peak_force_n,
        }


def load_factor(tau, ballistic_parameter: float, exponent: float, initial_ratio: float = 0.0):
    """X(tau) = F / (q_k S_2) of the exact solution, at fractions ``tau`` of t_f (1)."""
    tau = np.asarray(tau, dtype=float)
    s1, n, a = initial_ratio, exponent, ballistic_parameter
    growth = s1 + (1.0 - s1) * tau**n
    slowing = 1.0 + (s1 * tau + (1.0 - s1) * tau ** (n + 1.0) / (n + 1.0)) / a
    return growth / (slowing * slowing)


def pflanz_x1(
    ballistic_parameter: float, exponent: float, initial_ratio: float = 0.0
) -> tuple[float, float]:
    """Opening-load factor X_1 and the fraction tau* of t_f at which it occurs.

    Parameters
    ----------
    ballistic_parameter
        A = 2 M / (rho S_2 v_k t_f), > 0.
    exponent
        n of the drag-area law (t / t_f)^n, > 0.
    initial_ratio
        S_1 / S_2, the drag area at line stretch over the spread one, >= 0.
    """
    if not (ballistic_parameter > 0.0 and math.isfinite(ballistic_parameter)):
        raise ValueError(f'ballistic parameter {ballistic_parameter} must be finite and > 0')
    if not (exponent > 0.0 and math.isfinite(exponent)):
        raise ValueError(f'exponent {exponent} must be finite and > 0')
    if not (initial_ratio >= 0.0 and math.isfinite(initial_ratio)):
        raise ValueError(f'initial drag area ratio {initial_ratio} must be finite and >= 0')
    lo, hi = 0.0, 1.0
    best, best_tau = -math.inf, 0.0
    for _ in range(_REFINEMENTS + 1):
        grid = np.linspace(lo, hi, _GRID_POINTS)
        values = load_factor(grid, ballistic_parameter, exponent, initial_ratio)
        i = int(np.argmax(values))
        if values[i] >= best:
            best, best_tau = float(values[i]), float(grid[i])
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    return best, best_tau


def pflanz_estimate(inputs: OpeningInputs) -> PflanzEstimate:
    """Pflanz's estimate for the model inputs: the initial-inflation stage to (CA)_D,2.

    The drag area grows from (CA)_D,1 to (CA)_D,2 as (t / t_f1)^n (the model's first
    stage), at the deploy speed and the density at the deploy altitude, gravity and path
    angle left out; M is the system mass m_w + m_s, so the force is the drag on the whole
    system (the model's F_k acts on the load m_w: the same when m_s = 0, the default).
    """
    rho = float(density_kgpm3(inputs.deploy_altitude_m))
    spread = inputs.drag_area_spread_m2
    ballistic = (
        2.0 * inputs.total_mass_kg / (rho * spread * inputs.deploy_speed_mps * inputs.t_f1_s)
    )
    initial_ratio = inputs.drag_area_initial_m2 / spread
    x1, tau = pflanz_x1(ballistic, inputs.inflation_exponent, initial_ratio)
    q_k = 0.5 * rho * inputs.deploy_speed_mps**2
    return PflanzEstimate(
        x1=x1,
        ballistic_parameter=ballistic,
        peak_force_n=x1 * q_k * spread,
        peak_time_s=tau * inputs.t_f1_s,
    )
