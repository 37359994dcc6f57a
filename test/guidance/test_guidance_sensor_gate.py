"""The sensor samples a stack believes (guidance/navigation.py, issue 28 item 4).

:class:`SensorGate` keeps the last believed sample of each sensor and counts the others; the
reference controller only ever sees believed samples. Checked here: each kind of bad sample
the attack found (0 Pa, -100 Pa, NaN and 1e308 velocities, NaN fields, a NO_FIX fix at
(0, 0)) is refused for its reason, and a hypothesis test over every float in every field of
every sensor message (and any order of messages and control ticks) that never sees an
exception or a command outside [0, 1].
"""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import pytest

from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.navigation import (
    ALTITUDE_RANGE_M,
    fix_refusal,
    GLIDING,
    MAX_SPEED_MPS,
    NavigationSettings,
    PRESSURE_RANGE_PA,
    SampleRefusal,
    SensorGate,
    STATUS_NO_FIX,
)
from parafoil_sim.model.atmosphere import pressure_pa

TARGET = NavigationSettings(target_latitude_deg=47.397742, target_longitude_deg=8.545594)
#: A believed sample of each sensor: near the target, gliding at 10 m/s, the default field.
GOOD_FIX = (0.0, 0, 47.40, 8.55, 600.0)
GOOD_VELOCITY = (3.0, -9.0, -4.0)
GOOD_FIELD = (2.0e-5, 1.0e-6, -4.0e-5)
GOOD_PRESSURE = float(pressure_pa(600.0))


def filled_gate() -> SensorGate:
    gate = SensorGate()
    assert gate.offer_fix(*GOOD_FIX)
    assert gate.offer_velocity(*GOOD_VELOCITY)
    assert gate.offer_field(*GOOD_FIELD)
    assert gate.offer_pressure(GOOD_PRESSURE)
    return gate


@pytest.mark.parametrize(
    'offer, sample, reason',
    [
        ('offer_pressure', (0.0,), SampleRefusal.PRESSURE),
        ('offer_pressure', (-100.0,), SampleRefusal.PRESSURE),
        ('offer_pressure', (math.nan,), SampleRefusal.PRESSURE),
        ('offer_pressure', (1e6,), SampleRefusal.PRESSURE),
        ('offer_velocity', (math.nan, 0.0, -5.0), SampleRefusal.VELOCITY),
        ('offer_velocity', (1e308, 0.0, -5.0), SampleRefusal.VELOCITY),
        ('offer_velocity', (0.0, math.inf, -5.0), SampleRefusal.VELOCITY),
        ('offer_velocity', (MAX_SPEED_MPS, 1.0, 0.0), SampleRefusal.VELOCITY),
        ('offer_field', (math.nan, 0.0, -4e-5), SampleRefusal.FIELD),
        ('offer_field', (0.0, 0.0, 0.0), SampleRefusal.FIELD),
        ('offer_field', (1.0, 0.0, 0.0), SampleRefusal.FIELD),
        ('offer_fix', (1.0, STATUS_NO_FIX, 0.0, 0.0, 0.0), SampleRefusal.NO_FIX),
        ('offer_fix', (1.0, 0, math.nan, 8.5, 600.0), SampleRefusal.FIX),
        ('offer_fix', (1.0, 0, 91.0, 8.5, 600.0), SampleRefusal.FIX),
        ('offer_fix', (math.inf, 0, 47.4, 8.5, 600.0), SampleRefusal.FIX),
        ('offer_fix', (1.0, 0, 47.4, 8.5, 1e9), SampleRefusal.FIX),
    ],
)
def test_a_bad_sample_is_refused_for_its_reason_and_the_last_good_one_holds(offer, sample, reason):
    gate = filled_gate()
    before = gate.readings(GLIDING)
    assert getattr(gate, offer)(*sample) is False
    assert gate.ignored_by[reason] == 1 and gate.ignored == 1
    assert gate.readings(GLIDING) == before  # never steered on
    warning = gate.take_warning()
    assert f'1 {reason.value}' in warning and '1 so far' in warning
    assert gate.take_warning() is None  # said once


def test_the_ranges_are_the_ones_the_docs_give():
    # an independent value: the 1976 standard atmosphere's table, 1.197e3 Pa at 30 km
    # (isothermal above 11 km here: within 6 %) and 1.139e5 Pa at -1 km
    assert ALTITUDE_RANGE_M == (-1000.0, 30000.0)
    assert PRESSURE_RANGE_PA[1] == pytest.approx(1.13929e5, rel=1e-4)
    assert PRESSURE_RANGE_PA[0] == pytest.approx(1.197e3, rel=0.06)
    assert fix_refusal(0.0, 0, 90.0, 180.0, 0.0) is None  # the edges are fixes
    assert fix_refusal(0.0, 2, -90.0, -180.0, 0.0) is None  # GBAS fix


def test_good_samples_after_bad_ones_steer_finitely_and_each_nan_is_kept_out():
    gate, controller = SensorGate(), HomingController(TARGET)
    for k in range(200):
        t = 0.1 * k
        east, north = 3.0 + math.sin(0.05 * k), -9.0 + math.cos(0.05 * k)
        gate.offer_fix(t, 0, 47.40 - 1e-6 * k, 8.55, 600.0 - 0.4 * k)
        gate.offer_velocity(east, north, -4.0)
        gate.offer_field(*GOOD_FIELD)
        gate.offer_pressure(float(pressure_pa(600.0 - 0.4 * k)))
        if 50 <= k < 60:  # bad samples between the good ones, two of each kind per tick
            for bad in ((math.nan,) * 3, (1e308, 0.0, 0.0)):
                gate.offer_velocity(*bad)
            gate.offer_field(math.nan, 0.0, 0.0)
            gate.offer_field(math.nan, math.nan, math.nan)
            gate.offer_pressure(0.0)
            gate.offer_pressure(-100.0)
            gate.offer_fix(t, STATUS_NO_FIX, 0.0, 0.0, 0.0)
            gate.offer_fix(t, STATUS_NO_FIX, 0.0, 0.0, 0.0)
        command = controller.update(gate.readings(GLIDING))
        assert 0.0 <= command.left <= 1.0 and 0.0 <= command.right <= 1.0
    assert gate.ignored_by == dict.fromkeys(SampleRefusal, 20) | {SampleRefusal.FIX: 0}
    assert all(math.isfinite(v) for v in vars(controller.law.wind).values())


# --- any float in every field -------------------------------------------------------------

ANY = st.floats(allow_nan=True, allow_infinity=True)


def near(low: float, high: float):
    """Any float, or one in the range a sensor can read (so the controller runs at all)."""
    return st.one_of(ANY, st.floats(low, high))


FIX = st.tuples(
    st.just('fix'),
    near(0.0, 1e4),
    st.sampled_from([STATUS_NO_FIX, 0, 1, 2]),
    near(-90.0, 90.0),
    near(-180.0, 180.0),
    near(*ALTITUDE_RANGE_M),
)
VELOCITY = st.tuples(st.just('velocity'), *[near(-300.0, 300.0)] * 3)
FIELD = st.tuples(st.just('field'), *[near(-1e-4, 1e-4)] * 3)
PRESSURE = st.tuples(st.just('pressure'), near(*PRESSURE_RANGE_PA))
TICK = st.tuples(st.just('tick'), st.sampled_from([GLIDING, 'filling', 'idle']))
EVENTS = st.lists(st.one_of(FIX, VELOCITY, FIELD, PRESSURE, TICK, TICK), max_size=120)


@settings(max_examples=400, deadline=None)
@given(events=EVENTS)
def test_no_sensor_message_crashes_the_guidance_or_makes_a_command_non_finite(events):
    gate, controller = SensorGate(), HomingController(TARGET)
    refused = 0
    offers = {
        'fix': gate.offer_fix,
        'velocity': gate.offer_velocity,
        'field': gate.offer_field,
        'pressure': gate.offer_pressure,
    }
    for kind, *values in events:
        if kind != 'tick':
            before = gate.readings(GLIDING)
            if not offers[kind](*values):
                refused += 1
                assert gate.readings(GLIDING) == before
            continue
        readings = gate.readings(values[0])
        if readings is None:
            continue
        command = controller.update(readings)
        assert 0.0 <= command.left <= 1.0 and 0.0 <= command.right <= 1.0, (command, readings)
    assert gate.ignored == refused
