"""An independent integration of the rigid-body descent (rigid_body.md), for the tests.

Shares no code with parafoil_sim: the spec's equations written again from the text, in
matrix form (numpy), integrated by scipy's DOP853 at a tight tolerance, one brake row at a
time, ended by an event where the load reaches the ground. The density is the oracle's
(test/oracle.py, its own 1976 troposphere). Only a constant wind: the air frame is inertial.

State ``x = (north, east, down, phi, theta, psi, u, v, w, p, q, r)``: the centre of mass O
in world NED, the Z-Y-X Euler angles (integrated as such: the oracle holds away from 90 deg
of pitch), the velocity through the air and the rates in body FRD. Inputs are a plain dict
of the spec's names (``DEFAULTS``). :func:`oracle_state` reads the package's state (its
attitude a quaternion) into this one, by its own formulas.
"""

import math

import numpy as np
import oracle
from scipy.integrate import solve_ivp

#: Yakimenko's small system's ratios and coefficients (the spec's table) and a load.
DEFAULTS = {
    'load_mass_kg': 200.0,
    'parafoil_mass_kg': 0.0,
    'canopy_area_m2': 60.0,
    'ground_altitude_m': 0.0,
    'aspect_ratio': 2.35,
    'line_length_ratio': 0.5319,
    'payload_drag_area_ratio': 0.128,
    'apparent_mass': 1.0,
    'CL0': 0.24,
    'CLa': 2.14,
    'CLds': 0.167,
    'CD0': 0.12,
    'CDa2': 0.33,
    'CDds': 0.043,
    'CYb': -0.23,
    'Clp': -0.84,
    'Clda': -0.005,
    'Cm0': 0.1,
    'Cma': -0.72,
    'Cmq': -1.49,
    'Cnr': -0.27,
    'Cnda': 0.0115,
}

RTOL = 1e-11
ATOL = 1e-10


def euler_rates(angles, omega):
    """d(phi, theta, psi)/dt of the Z-Y-X angles at body rates ``omega = (p, q, r)``."""
    phi, theta, _ = angles
    p, q, r = omega
    return np.array(
        [
            p + math.tan(theta) * (q * math.sin(phi) + r * math.cos(phi)),
            q * math.cos(phi) - r * math.sin(phi),
            (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
        ]
    )


def quaternion_of_euler(phi, theta, psi):
    """The unit quaternion (scalar first) of Rz(psi) Ry(theta) Rx(phi): the product of the
    three turns' own quaternions, qz qy qx."""

    def product(a, b):
        return np.array(
            [
                a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
            ]
        )

    qx = np.array([math.cos(phi / 2), math.sin(phi / 2), 0.0, 0.0])
    qy = np.array([math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0])
    qz = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
    return product(product(qz, qy), qx)


def quaternion_matrix(e):
    """Body to world of a quaternion (scalar first), as the turn of v by e (0, v) e*."""
    w, x, y, z = np.asarray(e, dtype=float) / np.linalg.norm(e)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def euler_of_matrix(rot):
    """(phi, theta, psi) of a body-to-world rotation, Z-Y-X (pitch in [-pi/2, pi/2])."""
    return np.array(
        [
            math.atan2(rot[2, 1], rot[2, 2]),
            math.asin(max(-1.0, min(1.0, -rot[2, 0]))),
            math.atan2(rot[1, 0], rot[0, 0]),
        ]
    )


def oracle_state(y):
    """The oracle's state ``x`` of the package's rigid-body state ``y``.

    ``y = (north, east, h, e0, e1, e2, e3, u, v, w, p, q, r, s)`` (its attitude a quaternion,
    rigid_body.md's interface) to ``x = (north, east, down, phi, theta, psi, u, ..., r)``.
    """
    y = np.asarray(y, dtype=float)
    angles = euler_of_matrix(quaternion_matrix(y[3:7]))
    return np.concatenate([y[:2], [-y[2]], angles, y[7:13]])


def angle_difference(a, b):
    """a - b, wrapped into [-pi, pi) (the oracle's yaw is not wrapped; the package's is)."""
    return (np.asarray(a) - np.asarray(b) + math.pi) % (2 * math.pi) - math.pi


def euler_matrix(phi, theta, psi):
    """Body FRD to world NED: Rz(psi) Ry(theta) Rx(phi)."""
    cz, sz = math.cos(psi), math.sin(psi)
    cy, sy = math.cos(theta), math.sin(theta)
    cx, sx = math.cos(phi), math.sin(phi)
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ ry @ rx


class Body:
    """The geometry, mass and coefficients of one drop (from a dict of inputs)."""

    def __init__(self, values, gravity=oracle.G, aero=True):
        v = {**DEFAULTS, **values}
        self.v = v
        self.mass = v['load_mass_kg'] + v['parafoil_mass_kg']
        self.load_mass = v['load_mass_kg']
        self.S = v['canopy_area_m2']
        self.b = math.sqrt(v['aspect_ratio'] * self.S)
        self.c = self.S / self.b
        self.P = np.array([0.0, 0.0, -v['line_length_ratio'] * self.b])
        self.W = np.array([0.0, 0.0, 0.05319 * self.b])
        self.inertia = (
            self.mass
            * self.b**2
            * np.array([[0.21606, 0, 0.011575], [0, 0.10288, 0], [0.011575, 0, 0.041154]])
        )
        self.load_drag_area = v['payload_drag_area_ratio'] * self.S
        self.gravity = gravity
        self.aero = aero
        self.ground = v['ground_altitude_m']
        # Lissaman-Brown at P, per unit density
        b, c = self.b, self.c
        a, t = 0.05319 * b, 0.09375 * c
        ast, tst, ar = a / b, t / c, b / c
        self.apparent_diag = v['apparent_mass'] * np.array(
            [
                0.666 * (1 + 8 / 3 * ast**2) * t**2 * b,
                0.267 * (t**2 + 2 * a**2 * (1 - tst**2)) * c,
                0.785 * math.sqrt(1 + 2 * ast**2 * (1 - tst**2)) * ar / (1 + ar) * b * c**2,
                0.055 * ar / (1 + ar) * b**3 * c**2,
                0.0308 * ar / (1 + ar) * (1 + math.pi / 6 * (1 + ar) * ar * ast**2 * tst**2) * b
                * c**4,
                0.0555 * (1 + 8 * ast**2) * t**2 * b**3,
            ]
        )  # fmt: skip
        # The map (v_a, omega) -> (v_P, omega), built column by column from its definition
        jac = np.zeros((6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1.0
            jac[:3, k] = e[:3] + np.cross(e[3:], self.P)
            jac[3:, k] = e[3:]
        self.jac = jac

    def generalized_mass(self, rho):
        """diag(m, m, m, I) plus the apparent mass moved to O, at density rho."""
        rigid = np.zeros((6, 6))
        rigid[:3, :3] = self.mass * np.eye(3)
        rigid[3:, 3:] = self.inertia
        return rigid + rho * self.jac.T @ np.diag(self.apparent_diag) @ self.jac

    def loads(self, x, rho, left, right):
        """Aerodynamic force and moment about O, body axes (no gravity)."""
        va, om = x[6:9], x[9:12]
        if not self.aero:
            return np.zeros(3), np.zeros(3)
        v = self.v
        ds, da = (left + right) / 2, right - left
        vp = va + np.cross(om, self.P)
        speed = np.linalg.norm(vp)
        alpha = math.atan2(vp[2], vp[0])
        beta = math.asin(vp[1] / speed)
        qs = 0.5 * rho * speed**2 * self.S
        cl = v['CL0'] + v['CLa'] * alpha + v['CLds'] * ds
        cd = v['CD0'] + v['CDa2'] * alpha**2 + v['CDds'] * ds
        f_p = qs * (
            cl * np.array([math.sin(alpha), 0, -math.cos(alpha)])
            - cd * vp / speed
            + v['CYb'] * beta * np.array([0.0, 1.0, 0.0])
        )
        p, q, r = om
        m_p = qs * np.array(
            [
                self.b * (v['Clp'] * p * self.b / (2 * speed) + v['Clda'] * da),
                self.c * (v['Cm0'] + v['Cma'] * alpha + v['Cmq'] * q * self.c / (2 * speed)),
                self.b * (v['Cnr'] * r * self.b / (2 * speed) + v['Cnda'] * da),
            ]
        )
        vw = va + np.cross(om, self.W)
        f_w = -0.5 * rho * self.load_drag_area * np.linalg.norm(vw) * vw
        return f_p + f_w, m_p + np.cross(self.P, f_p) + np.cross(self.W, f_w)

    def rhs(self, x, left, right, wind_ne=(0.0, 0.0)):
        phi, theta, psi = x[3:6]
        rot = euler_matrix(phi, theta, psi)
        rho = oracle.density(-x[2])
        va, om = x[6:9], x[9:12]
        force, moment = self.loads(x, rho, left, right)
        force = force + rot.T @ np.array([0.0, 0.0, self.mass * self.gravity])
        mass = self.generalized_mass(rho)
        mom = mass @ x[6:12]
        p_lin, h_ang = mom[:3], mom[3:]
        rhs = np.concatenate(
            [force - np.cross(om, p_lin), moment - np.cross(om, h_ang) - np.cross(va, p_lin)]
        )
        acc = np.linalg.solve(mass, rhs)
        pos = rot @ va + np.array([wind_ne[0], wind_ne[1], 0.0])
        return np.concatenate([pos, euler_rates(x[3:6], om), acc])

    def load_altitude(self, x):
        return -(x[2] + (euler_matrix(*x[3:6]) @ self.W)[2])


def fly(values, x0, t0, t_end, brakes=(), wind_ne=(0.0, 0.0), gravity=oracle.G, aero=True):
    """Integrate from ``x0`` at ``t0`` to ``t_end`` or touchdown of the load.

    ``brakes`` rows ``(time_s, left, right)`` held until the next (zero before the first).
    Returns ``(t, x)`` at the end, and the dense solutions per row for sampling.
    """
    body = Body(values, gravity, aero)
    rows = [(t0, 0.0, 0.0)] + [row for row in brakes if row[0] > t0]
    for row in brakes:
        if row[0] <= t0:
            rows[0] = (t0, row[1], row[2])
    pieces = []
    x, t = np.asarray(x0, dtype=float), t0
    for k, (_, left, right) in enumerate(rows):
        stop = rows[k + 1][0] if k + 1 < len(rows) else t_end
        stop = min(stop, t_end)
        if stop <= t:
            continue

        def ground(_, s):
            return body.load_altitude(s) - body.ground

        ground.terminal = True
        ground.direction = -1
        sol = solve_ivp(
            lambda _, s, left=left, right=right: body.rhs(s, left, right, wind_ne),
            (t, stop),
            x,
            method='DOP853',
            rtol=RTOL,
            atol=ATOL,
            dense_output=True,
            events=ground,
        )
        assert sol.success, sol.message
        pieces.append(sol)
        t, x = sol.t[-1], sol.y[:, -1]
        if sol.status == 1:
            break
    return t, x, pieces, body
