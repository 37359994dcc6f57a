"""Physical identities of the guided descent (guided_descent.md) that any correct flight obeys.

Each identity comes from mechanics, not from the equations as written: a coordinated turn,
the work of the drag, Galilean invariance under a constant wind, and Newton's law in the
ground frame through a wind gradient (which checks the shear term without restating it).
They run on every engine in :data:`ENGINES` that flies the guided descent: the oracle
(test/oracle.py, solve_ivp at rtol 1e-12) is the first; the model's engines join it as they
learn the three-dimensional flight.
"""

import bisect
import itertools
import math

import numpy as np
import oracle
import pytest
from scipy.integrate import quad

from parafoil_sim.model import dynamics, guided, guided_stepper, OpeningInputs
from parafoil_sim.model.parameters import SPECS_BY_NAME

G = 9.80665  # m/s^2, standard gravity (3rd CGPM, 1901)


def fly_oracle(values, brakes=(), profile=None, glide_s=10.0):
    """The oracle's trajectory: ``state(t)`` = (v, theta, psi, h, E, N, phi), ``end_s``."""
    return oracle.simulate_guided(values, brakes, profile, glide_s)


class SteppedFlight:
    """The model's stepper flown over a fine grid, read between grid points by cubic Hermite
    interpolation of its states and slopes (error ~ (10 ms)^4 y'''' / 384, far below the
    checks' bounds); each grid cell keeps the stage and brakes of its steps, so no
    interpolation reaches across a kink or a change of command."""

    GRID_S = 0.01

    def __init__(self, values, brakes=(), profile=None, glide_s=10.0):
        opening = {k: v for k, v in values.items() if k in SPECS_BY_NAME}
        extra = {k: v for k, v in values.items() if k not in SPECS_BY_NAME}
        wind = guided.WindProfile()
        if profile is not None:
            wind = guided.WindProfile(profile.h, profile.e, profile.n)
        inputs = OpeningInputs(**opening)
        where = guided.GuidedInputs(**extra, wind_profile=wind)
        stepper = guided_stepper.GuidedStepper(inputs, where, glide_step_s=0.02)
        c, g = stepper._c, stepper._g
        end = inputs.t_f2_s + glide_s
        rows = {float(t): (left, right) for t, left, right in brakes}
        times = set(np.arange(0.0, end, self.GRID_S).tolist()) | {end, *rows}
        times |= {inputs.t_f1_s, inputs.t_f2_s}
        self.cells = []
        t_prev, y_prev = 0.0, stepper.state
        if 0.0 in rows:
            stepper.set_command(*rows[0.0])
        for t in sorted(x for x in times if 0.0 < x <= end):
            stage = dynamics.step_stage(t_prev, c)
            brakes_now = stepper.command if stage == 2 else (0.0, 0.0)
            stepper.advance_to(t)
            t1, y1 = stepper.time_s, stepper.state
            layer = guided.wind_layer(y_prev[3], -y_prev[0] * math.sin(y_prev[1]), g)
            k0 = guided.guided_slopes(stage, layer, t_prev, y_prev, c, g, *brakes_now)
            k1 = guided.guided_slopes(stage, layer, t1, y1, c, g, *brakes_now)
            self.cells.append((t_prev, t1, np.array(y_prev), np.array(y1), np.array(k0),
                               np.array(k1)))  # fmt: skip
            if t in rows:
                stepper.set_command(*rows[t])
            t_prev, y_prev = t1, y1
            if stepper.landed:
                break
        self.landed = stepper.landed
        self.end_s = stepper.time_s

    def state(self, t):
        """State (v, theta, psi, h, E, N, phi) at time t (a kink belongs to the earlier cell)."""
        ends = [cell[1] for cell in self.cells]
        j = min(bisect.bisect_left(ends, t), len(self.cells) - 1)
        t0, t1, y0, y1, k0, k1 = self.cells[j]
        h = t1 - t0
        s = min(max((t - t0) / h, 0.0), 1.0) if h > 0 else 0.0
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        y = h00 * y0 + h10 * h * k0 + h01 * y1 + h11 * h * k1
        return [float(x) for x in y[:7]]


#: (name, fly) of every engine that flies the guided descent.
ENGINES = [('oracle', fly_oracle), ('stepper', SteppedFlight)]
ENGINE_IDS = [name for name, _ in ENGINES]
FLY = [fly for _, fly in ENGINES]

#: A 2-minute flight: high enough not to land, a right turn, a symmetric pull, a left turn.
HIGH = {'deploy_altitude_m': 2000.0}
SCHEDULE = [(0.0, 0.0, 0.6), (30.0, 0.5, 0.5), (45.0, 0.8, 0.1), (70.0, 0.0, 0.0)]


def _t_f2(values):
    return oracle.Drop({k: v for k, v in values.items() if k in oracle.DEFAULTS}).t_f2


@pytest.mark.parametrize('fly', FLY, ids=ENGINE_IDS)
@pytest.mark.parametrize('right', [0.3, 1.0])
def test_coordinated_turn_rate(fly, right):
    """A steady bank phi: psi_dot = g tan(phi) / v once the path has settled.

    From the normal force balance of a level-path turn (L cos phi = M g cos theta, and the
    horizontal component L sin phi turns the air velocity, v cos theta psi_dot): exact when
    theta is constant. Here the density rises as the load sinks, so dtheta/dt is not quite
    zero; the relative residual it leaves, tan(phi) dtheta/dt / cos(theta) over g tan(phi)/v,
    is v |dtheta/dt| / (g cos theta), and it is bounded by its own measured value below.
    """
    flight = fly(HIGH, brakes=[(0.0, 0.0, right)], glide_s=90.0)
    t = _t_f2(HIGH) + 80.0  # 80 bank time constants and a few phugoid periods after full open
    v, theta, _, _, _, _, phi = flight.state(t)
    assert phi == pytest.approx(math.radians(20.0 * right), rel=1e-12)  # the lag has settled
    step = 1e-3
    psi_dot = (flight.state(t + step)[2] - flight.state(t - step)[2]) / (2 * step)
    theta_dot = (flight.state(t + step)[1] - flight.state(t - step)[1]) / (2 * step)
    expected = G * math.tan(phi) / v
    non_steady = v * abs(theta_dot) / (G * math.cos(theta))
    assert non_steady < 1e-4  # the path has settled: the identity applies
    assert psi_dot == pytest.approx(expected, rel=non_steady + 1e-7)


@pytest.mark.parametrize('fly', FLY, ids=ENGINE_IDS)
def test_energy_in_the_air_frame_falls_by_the_drags_work(fly):
    """No shear: d/dt (v^2 / 2 + g h) = -D v / M; lift, bank and heading do no work.

    The drag power is integrated (scipy quad) on the engine's trajectory, with the drag area
    (the glide area scaled by the symmetric brake) and the density as the oracle writes them.
    """
    values = {**HIGH, 'wind_east_mps': 4.0}  # a constant wind: no shear, no change
    flight = fly(values, brakes=SCHEDULE, glide_s=120.0)
    drop = oracle.GuidedDrop(values, SCHEDULE)
    d = drop.drop
    end = flight.end_s
    edges = [0.0, d.t_f1, d.t_f2, *[t for t, _, _ in SCHEDULE if d.t_f2 < t < end], end]

    def energy(t):
        v, _, _, h, _, _, _ = flight.state(t)
        return 0.5 * v * v + G * h

    def drag_power(t, stage):
        state = flight.state(t)
        return drop.accelerations(stage, t, state)[0] * state[0]

    stages = [oracle.INITIAL, oracle.FILLING] + [oracle.OPEN] * (len(edges) - 3)
    scale = energy(0.0)
    dissipated, worst = 0.0, 0.0
    for (a, b), stage in zip(itertools.pairwise(edges), stages, strict=True):
        for lo, hi in itertools.pairwise(np.linspace(a, b, 20)):
            part, error = quad(drag_power, lo, hi, args=(stage,), epsabs=0.0, epsrel=1e-12)
            assert error < 1e-10 * scale
            dissipated += part
            worst = max(worst, abs(energy(hi) - energy(0.0) + dissipated))
    assert dissipated > 0.2 * scale  # not vacuous: the drag took a fifth of it or more
    assert worst <= 1e-9 * scale


@pytest.mark.parametrize('fly', FLY, ids=ENGINE_IDS)
def test_constant_wind_is_the_exact_drift_of_the_calm_flight(fly):
    """Galilean invariance: in a constant wind the flight through the air is the calm one,
    and the ground position is the calm one plus wind x t; touchdown comes at the same time."""
    values = {'deploy_altitude_m': 600.0}
    calm = fly(values, brakes=SCHEDULE, glide_s=300.0)
    windy = fly({**values, 'wind_east_mps': 6.0, 'wind_north_mps': -3.5}, SCHEDULE, None, 300.0)
    assert calm.landed and windy.landed  # it ends at touchdown, inside the glide
    assert windy.end_s == pytest.approx(calm.end_s, abs=1e-9)
    for t in np.linspace(0.0, calm.end_s, 97):
        a, b = calm.state(t), windy.state(t)
        for k in (oracle.V, oracle.THETA, oracle.PSI, oracle.H, oracle.PHI):
            assert b[k] == pytest.approx(a[k], rel=1e-9, abs=1e-9), (t, k)
        assert b[oracle.EAST] == pytest.approx(a[oracle.EAST] + 6.0 * t, abs=1e-6)
        assert b[oracle.NORTH] == pytest.approx(a[oracle.NORTH] - 3.5 * t, abs=1e-6)


@pytest.mark.parametrize('fly', FLY, ids=ENGINE_IDS)
def test_a_one_row_profile_is_that_constant_wind(fly):
    values = {'deploy_altitude_m': 600.0}
    constant = fly({**values, 'wind_east_mps': -2.0, 'wind_north_mps': 5.0}, SCHEDULE, None, 300.0)
    one_row = oracle.WindProfile([350.0], [-2.0], [5.0])
    profiled = fly(values, SCHEDULE, one_row, 300.0)
    assert profiled.end_s == pytest.approx(constant.end_s, abs=1e-9)
    for t in np.linspace(0.0, constant.end_s, 53):
        assert profiled.state(t) == pytest.approx(constant.state(t), rel=1e-9, abs=1e-7)


#: A wind that turns and grows with height (a shear of up to 0.02 /s), rows below and above
#: the flight's altitudes.
SHEAR = oracle.WindProfile(
    [0.0, 300.0, 800.0, 1500.0], [1.0, 4.0, 9.0, 9.0], [0.0, -3.0, -8.0, -4.0]
)


def _aero_and_gravity_enu(state, drag, lift):
    """Aerodynamic force over mass plus gravity, ENU, m/s^2: drag against the air velocity,
    lift normal to it, tilted right by the bank."""
    v, theta, psi, _, _, _, phi = state
    along = np.array(
        [math.cos(theta) * math.sin(psi), math.cos(theta) * math.cos(psi), -math.sin(theta)]
    )
    up_normal = np.array(
        [math.sin(theta) * math.sin(psi), math.sin(theta) * math.cos(psi), math.cos(theta)]
    )
    right = np.array([math.cos(psi), -math.sin(psi), 0.0])
    lift_dir = math.cos(phi) * up_normal + math.sin(phi) * right
    return -drag * along + lift * lift_dir + np.array([0.0, 0.0, -G])


@pytest.mark.parametrize('fly', FLY, ids=ENGINE_IDS)
def test_newton_in_the_ground_frame_through_a_wind_gradient(fly):
    """The shear term by Newton: the ground velocity (air velocity + w(h)) changes only by
    gravity and the aerodynamic force, however the wind varies with height.

    The ground velocity is differentiated numerically (central differences of 1 ms on the
    engine's trajectory, an error ~ (1 ms)^2 x its third derivative, far below the bound);
    the force comes from the oracle's drag and lift at the state.
    """
    values = {'deploy_altitude_m': 1200.0, 'track_heading_deg': 70.0}
    flight = fly(values, SCHEDULE, SHEAR, 200.0)
    drop = oracle.GuidedDrop(values, SCHEDULE, SHEAR)

    def ground_velocity(t):
        v, theta, psi, h, _, _, _ = flight.state(t)
        w_e, w_n, _, _ = SHEAR.at(h)
        return np.array(
            [
                v * math.cos(theta) * math.sin(psi) + w_e,
                v * math.cos(theta) * math.cos(psi) + w_n,
                -v * math.sin(theta),
            ]
        )

    d = drop.drop
    checked, worst = 0, 0.0
    step = 1e-3
    for t in np.linspace(d.t_f2 + 1.0, flight.end_s - 1.0, 150):
        heights = [flight.state(t + k * step)[oracle.H] for k in (-1, 1)]
        kinks = [t_b for t_b, _, _ in SCHEDULE] + [d.t_f1, d.t_f2]
        if any(min(heights) <= row <= max(heights) for row in SHEAR.h):
            continue  # the gradient jumps at a row: no derivative there
        if any(abs(t - kink) < 2 * step for kink in kinks):
            continue
        state = flight.state(t)
        drag, lift = drop.accelerations(oracle.OPEN, t, state)
        accel = (ground_velocity(t + step) - ground_velocity(t - step)) / (2 * step)
        force = _aero_and_gravity_enu(state, drag, lift)
        worst = max(worst, float(np.max(np.abs(accel - force))))
        checked += 1
    assert checked > 100
    assert worst < 1e-5  # m/s^2; the shear term alone is up to 0.02 /s x 3 m/s = 0.06 m/s^2
