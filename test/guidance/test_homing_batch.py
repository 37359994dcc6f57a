"""HomingController.batch against the one-flight controllers, tick by tick.

Real flights are flown once by ``fly_guided`` with the one-flight ``HomingController`` in
the loop (sensor noise on), and their readings recorded: a wind, so that the final leg comes;
a release over the target, so that the law loiters; a far target, out of reach; a calm; the
rigid body. The recordings are replayed through ``HomingController.batch`` and through
``OneAtATime`` of one-flight controllers, in lockstep, with the flights starting to glide at
different ticks and dropping out (landed) at different ticks; every command, mode and notice
must agree. The one-flight controllers are the reference: they are the law as it always was
(their own tests check it against a plant written from first principles).

The batch is the same functions compiled, with a correctly rounded ``math.hypot`` as Python's
(guidance/compiled.py): the commands, modes and notices agree exactly.
"""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from suite_groups import shared_fixtures

from parafoil_sim.guidance import compiled
from parafoil_sim.guidance.batch import batch_of, NavigationBatch, OneAtATime
from parafoil_sim.guidance.controller import COMPILED_SOURCES, HomingBatch, HomingController
from parafoil_sim.guidance.flight import fly_guided, navigation_settings
from parafoil_sim.guidance.homing import (
    GuidanceMode,
    HomingGains,
    RING_COLUMNS,
    RING_START_SAMPLES,
)
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

pytestmark = shared_fixtures(__name__)

INPUTS = OpeningInputs(deploy_altitude_m=800.0)

#: (target east, north of the release, m; wind east, north, m/s; plant; what it shows)
FLIGHTS = (
    (400.0, -300.0, 3.0, 1.0, 'point_mass', 'a wind: the final leg'),
    (0.0, 0.0, 1.0, -0.5, 'point_mass', 'released over the target: it loiters'),
    (6000.0, 0.0, 2.0, 0.0, 'point_mass', 'far: out of reach'),
    (-500.0, 500.0, 0.0, 0.0, 'point_mass', 'a calm: no final leg'),
    (300.0, 300.0, 2.0, 2.0, 'rigid_body', 'the rigid body'),
)


class Recording:
    """A controller in the loop that keeps what it was shown."""

    def __init__(self, controller):
        self.controller = controller
        self.readings: list = []

    def update(self, readings):
        self.readings.append(readings)
        return self.controller.update(readings)


@pytest.fixture(scope='module')
def recorded():
    """(navigation settings, the readings of each tick) of each of FLIGHTS."""
    flights = []
    for k, (east, north, wind_e, wind_n, plant, _) in enumerate(FLIGHTS):
        lat, lon = Telemetry(INPUTS, TelemetrySettings()).geodetic_deg(east, north, 0.0)
        settings = TelemetrySettings(sensor_noise=True, noise_seed=k, wind_east_mps=wind_e,
                                     wind_north_mps=wind_n, target_latitude_deg=lat,
                                     target_longitude_deg=lon)  # fmt: skip
        navigation = navigation_settings(settings, INPUTS, plant)
        recording = Recording(HomingController(navigation))
        result = fly_guided(INPUTS, recording, settings=settings, descent_model=plant)
        assert result.landing is not None
        flights.append((navigation, recording.readings))
    return flights


def lockstep(recorded, delays, cuts):
    """The NavigationBatch of each tick: flight k glides ``delays[k]`` ticks late (its first,
    unsteered reading repeated) and drops out ``cuts[k]`` ticks before its end."""
    sequences = [
        [readings[0]] * delay + readings[: len(readings) - cut]
        for (_, readings), delay, cut in zip(recorded, delays, cuts, strict=True)
    ]
    dt = recorded[0][1][1].time_s - recorded[0][1][0].time_s
    for tick in range(max(len(s) for s in sequences)):
        rows = [(k, s[tick]) for k, s in enumerate(sequences) if tick < len(s)]
        yield NavigationBatch(
            time_s=tick * dt,
            flights=np.array([k for k, _ in rows]),
            state_time_s=np.array([r.time_s for _, r in rows]),  # each flight's own time
            **{
                field.name: np.array([getattr(r, field.name) for _, r in rows])
                for field in dataclasses.fields(NavigationBatch)
                if field.name not in ('time_s', 'flights', 'state_time_s')
            },
        )


def replay(recorded, gains, delays, cuts):
    """Both paths on the same ticks: the largest difference of brakes, the modes and notices
    of each (modes per tick and flight; notices as (flight, message) in the order said)."""
    settings = [navigation for navigation, _ in recorded]
    fast = HomingController.batch(settings, gains)
    slow = OneAtATime([HomingController(s, gains) for s in settings])
    worst, modes, notices = 0.0, {'fast': [], 'slow': []}, {'fast': [], 'slow': []}
    for readings in lockstep(recorded, delays, cuts):
        left, right = fast.update_batch(readings)
        want_left, want_right = slow.update_batch(readings)
        worst = max(worst, np.max(np.abs(left - want_left)), np.max(np.abs(right - want_right)))
        for flight in readings.flights:
            modes['fast'].append(fast.mode(int(flight)))
            modes['slow'].append(slow.controllers[int(flight)].law.mode)
            notices['slow'] += [
                (int(flight), text) for text in slow.controllers[int(flight)].take_notices()
            ]
        notices['fast'] += fast.take_notices()
    return worst, modes, notices, fast, slow


def test_the_recordings_show_every_mode_and_an_out_of_reach(recorded):
    """What the comparisons below rely on: each mode is flown, a target is out of reach, and
    the flights reach gliding at one tick (so the delays below are what staggers them)."""
    _, modes, notices, _, _ = replay(recorded, None, [0] * len(FLIGHTS), [0] * len(FLIGHTS))
    assert set(modes['slow']) == set(GuidanceMode)
    assert 2 in {flight for flight, _ in notices['slow']}


@pytest.mark.parametrize(
    'gains',
    [None, HomingGains(wind_window_s=5.0, heading_gain_per_rad=2.5, final_leg_time_s=30.0)],
    ids=['default gains', 'short window'],
)
def test_the_batch_gives_each_flight_the_one_flight_commands(recorded, gains):
    delays = [0, 7, 31, 3, 12]
    cuts = [0, 95, 12, 240, 41]
    worst, modes, notices, fast, slow = replay(recorded, gains, delays, cuts)
    assert worst == 0.0
    assert modes['fast'] == modes['slow']
    assert notices['fast'] == notices['slow'] and notices['slow']
    for flight, controller in enumerate(slow.controllers):  # the wind estimates they hold
        want, got = controller.law.wind, fast.wind_estimate(flight)
        assert got == want
    # the rings start at 64 samples: a 30 s window at 10 Hz (301) grew them, a 5 s one did not
    samples = fast.ring.shape[1] // RING_COLUMNS
    window_ticks = (gains or HomingGains()).wind_window_s * 10.0
    assert samples > window_ticks
    assert (samples > RING_START_SAMPLES) == (window_ticks > RING_START_SAMPLES)


def test_batch_of_the_reference_is_its_batch(recorded):
    settings = [navigation for navigation, _ in recorded]
    batch = batch_of(HomingController, settings)
    assert isinstance(batch, HomingBatch) and len(batch) == len(settings)


def test_the_compiled_hypot_is_pythons():
    """numba's math.hypot is the C library's, off Python's in the last bit for 0.2 % of pairs;
    the batch's (compiled.correctly_rounded_hypot) must be Python's on every pair tried: the
    magnitudes a drop meets (wind, velocities, field in tesla, distances) and far beyond."""
    rng = np.random.default_rng(27)
    x = rng.normal(size=100_000) * 10.0 ** rng.uniform(-9.0, 9.0, 100_000)
    y = rng.normal(size=100_000) * 10.0 ** rng.uniform(-9.0, 9.0, 100_000)
    x[:50_000] = rng.normal(scale=10.0, size=50_000)
    y[:50_000] = rng.normal(scale=10.0, size=50_000)
    specials = [(0.0, 0.0), (-0.0, 3.0), (3.0, -4.0), (math.inf, math.nan), (1e-310, 3e-310)]
    pairs = [*zip(x.tolist(), y.tolist(), strict=True), *specials]
    hypot = compiled.build(COMPILED_SOURCES).correctly_rounded_hypot
    wrong = [(a, b) for a, b in pairs if hypot(a, b) != math.hypot(a, b)]
    assert wrong == []


#: A fresh interpreter starts the node's module, flies a one-flight tick, then builds a batch:
#: numba after each step (it must come with the batch only).
ONE_FLIGHT_THEN_BATCH = """
import sys
import parafoil_sim.node.homing_guidance
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.navigation import NavigationInputs, NavigationSettings
settings = NavigationSettings(47.4, 8.5)
controller = HomingController(settings)
controller.update(NavigationInputs(0.0, 47.4, 8.5, 500.0, 8.0, 1.0, -3.0, (3e-5, 0.0, -2e-5),
                                   95000.0, 'gliding'))
print('numba' in sys.modules)
HomingController.batch([settings])
print('numba' in sys.modules)
"""


def test_the_one_flight_path_never_imports_numba():
    """The node and fly_guided run the plain functions: numba's 0.6 s import is the batch's."""
    done = subprocess.run(
        [sys.executable, '-c', ONE_FLIGHT_THEN_BATCH], capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ['False', 'True']
