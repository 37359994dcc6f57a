"""The reference guidance law alone, on a kinematic canopy written here from first principles.

The plant: a canopy at a constant airspeed V and sink rate, heading psi, bank phi lagging
the command max_bank * delta_a with a first-order time constant, the coordinated turn
psi_dot = g tan(phi) / V, and a constant wind. It shares no code with the package.
"""

import math

import pytest

from parafoil_sim.guidance.homing import (
    BrakeCommand,
    GuidanceMode,
    HomingGuidance,
    Navigation,
    WindEstimator,
)

G = 9.80665
AIRSPEED = 9.4  # m/s through the air, as the validation canopy's glide
GLIDE_RAD = math.atan2(12.6, 34.8)
HORIZONTAL = AIRSPEED * math.cos(GLIDE_RAD)
SINK = AIRSPEED * math.sin(GLIDE_RAD)
MAX_BANK = math.radians(20.0)
BANK_TAU = 1.0
DT = 0.1


def fly(guidance, east, north, height, heading, wind=(0.0, 0.0), dt=DT):
    """Fly the plant under ``guidance`` to the ground; returns the track and the modes."""
    phi, t = 0.0, 0.0
    track, modes = [], set()
    while height > 0.0:
        v_e = HORIZONTAL * math.sin(heading) + wind[0]
        v_n = HORIZONTAL * math.cos(heading) + wind[1]
        nav = Navigation(t, east, north, height, v_e, v_n, -SINK, heading, True)
        command = guidance.update(nav)
        modes.add(guidance.mode)
        assert 0.0 <= command.left <= 1.0 and 0.0 <= command.right <= 1.0
        phi_cmd = MAX_BANK * (command.right - command.left)
        steps = 10
        for _ in range(steps):  # the plant at dt / 10, the law at dt
            h = dt / steps
            phi += (phi_cmd - phi) / BANK_TAU * h
            heading += G * math.tan(phi) / AIRSPEED * h
            east += (HORIZONTAL * math.sin(heading) + wind[0]) * h
            north += (HORIZONTAL * math.cos(heading) + wind[1]) * h
            height -= SINK * h
        t += dt
        track.append((t, east, north, height, heading))
    return track, modes


def test_not_gliding_brakes_off():
    nav = Navigation(0.0, 100.0, 0.0, 500.0, 0.0, 30.0, -20.0, 0.0, False)
    guidance = HomingGuidance()
    assert guidance.update(nav) == BrakeCommand(0.0, 0.0)
    assert guidance.mode is GuidanceMode.WAITING


def test_wind_estimate_in_a_turn():
    estimator = WindEstimator(window_s=30.0)
    wind = (3.0, -4.0)
    heading = 0.0
    for i in range(300):  # a full turn in 30 s
        heading = 2 * math.pi * i / 300
        v_e = HORIZONTAL * math.sin(heading) + wind[0]
        v_n = HORIZONTAL * math.cos(heading) + wind[1]
        nav = Navigation(i * 0.1, 0, 0, 500, v_e, v_n, -SINK, heading, True)
        estimate = estimator.update(nav)
    assert estimate.east_mps == pytest.approx(3.0, abs=0.01)
    assert estimate.north_mps == pytest.approx(-4.0, abs=0.01)
    assert estimate.airspeed_mps == pytest.approx(HORIZONTAL, abs=0.01)
    assert estimate.sink_mps == pytest.approx(SINK, rel=1e-9)


def test_wind_estimate_after_the_window_slid_for_an_hour_is_the_windows_least_squares():
    """The estimator keeps running sums; after 36 000 ticks (the window slid 120 times) its
    fit must still be the ridge least squares of the window's own samples, solved here by
    numpy (lstsq on the augmented system), to 1e-9 m/s."""
    import numpy as np

    rng = np.random.default_rng(4)
    estimator = WindEstimator(window_s=30.0)
    rows = []
    heading = 0.0
    for i in range(36_000):
        heading += rng.normal(0.0, 0.05)
        v_e = HORIZONTAL * math.sin(heading) + 3.0 + rng.normal(0.0, 0.3)
        v_n = HORIZONTAL * math.cos(heading) - 1.0 + rng.normal(0.0, 0.3)
        estimate = estimator.update(Navigation(i * 0.1, 0, 0, 500, v_e, v_n, -SINK, heading, True))
        rows.append((i * 0.1, v_e, v_n, heading))
    t_end = rows[-1][0]
    window = np.array([r for r in rows if r[0] >= t_end - 30.0])
    n = len(window)
    ridge = math.sqrt(WindEstimator.RIDGE * n)
    # unknowns (w_E, w_N, V); rows: v_E = w_E + V sin psi, v_N = w_N + V cos psi; ridge on w
    a = np.zeros((2 * n + 2, 3))
    b = np.zeros(2 * n + 2)
    a[:n, 0], a[:n, 2], b[:n] = 1.0, np.sin(window[:, 3]), window[:, 1]
    a[n : 2 * n, 1], a[n : 2 * n, 2], b[n : 2 * n] = 1.0, np.cos(window[:, 3]), window[:, 2]
    a[2 * n, 0] = a[2 * n + 1, 1] = ridge
    (w_e, w_n, airspeed), *_ = np.linalg.lstsq(a, b, rcond=None)
    spread = 1.0 - (np.sin(window[:, 3]).sum() ** 2 + np.cos(window[:, 3]).sum() ** 2) / n**2
    assert spread > WindEstimator.MIN_HEADING_SPREAD  # the fit is the one returned
    assert estimate.east_mps == pytest.approx(w_e, abs=1e-9)
    assert estimate.north_mps == pytest.approx(w_n, abs=1e-9)
    assert estimate.airspeed_mps == pytest.approx(airspeed, abs=1e-9)


def test_calm_from_above_the_target_spirals_down_onto_it():
    track, modes = fly(HomingGuidance(), 0.0, 0.0, 1000.0, 0.0)
    _, east, north, _, _ = track[-1]
    assert GuidanceMode.LOITER in modes
    assert math.hypot(east, north) < 50.0
    # it stays over the target all the way down: never further than a loiter circle
    assert max(math.hypot(e, n) for _, e, n, _, _ in track) < 150.0


def test_strong_wind_backs_onto_the_target_into_the_wind():
    """A wind stronger than the canopy (10 m/s against 8.8 m/s): released upwind, it stays
    upwind while it loiters and backs onto the target facing into the wind."""
    wind = (10.0, 0.0)  # towards east
    track, modes = fly(HomingGuidance(), -2000.0, 300.0, 800.0, math.pi, wind)
    _, east, north, _, heading = track[-1]
    assert GuidanceMode.FINAL in modes
    assert math.hypot(east, north) < 25.0
    assert abs(math.degrees(heading) % 360.0 - 270.0) < 15.0  # heading west, into the wind
    assert max(e for _, e, _, h, _ in track if h > 100.0) < 0.0  # upwind until the last 100 m


def test_moderate_wind_lands_near_the_target_into_the_wind():
    wind = (-3.0, 4.0)  # 5 m/s towards north-west
    track, modes = fly(HomingGuidance(), 800.0, -600.0, 1000.0, 0.0, wind)
    _, east, north, _, heading = track[-1]
    assert math.hypot(east, north) < 50.0
    upwind = math.degrees(math.atan2(3.0, -4.0)) % 360.0
    assert abs((math.degrees(heading) - upwind + 180.0) % 360.0 - 180.0) < 15.0


def test_out_of_reach_flies_straight_at_it_and_says_so_once():
    guidance = HomingGuidance()
    track, modes = fly(guidance, 5000.0, 0.0, 500.0, math.radians(200.0))
    notices = guidance.take_notices()
    assert len(notices) == 1 and 'out of reach' in notices[0]
    assert guidance.take_notices() == []
    assert modes <= {GuidanceMode.HOMING, GuidanceMode.FINAL}
    # after the first turn onto it, it flies due west at the target
    late = [heading for t, _, _, _, heading in track if t > 20.0]
    assert max(abs(math.degrees(h) % 360.0 - 270.0) for h in late) < 2.0
