"""Standard normals of a counter-based generator: numpy's Philox4x64-10 and ziggurat, compiled.

The numbers of ``numpy.random.Generator(numpy.random.Philox(key=k, counter=c))
.standard_normal(m)``, to the bit (test/model/test_philox_normals.py holds them to numpy's),
written here so that :mod:`.compiled` compiles them like every engine: one call draws the
normals of many streams (the sensor noise of all the drops of a lockstep tick,
:mod:`parafoil_sim.sensors.noise`).

- **Philox4x64-10** (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC 2011):
  a counter of four 64-bit words, a key of two, ten rounds of two 64 x 64 -> 128 bit
  products (here by 32-bit halves, so that no sum overflows), the key bumped by the Weyl
  constants between rounds. numpy's stream keeps a buffer of four words: a draw with an
  empty buffer first adds one to the counter (carrying into the next word) and hashes it.
- **The ziggurat** of numpy's ``random_standard_normal``: 256 layers of area ``v`` under
  exp(-x^2/2), the base one with the tail beyond ``r``. A draw's low 8 bits pick the layer,
  the next its sign, the next 52 the abscissa; outside the layer's core it is the tail
  (Marsaglia's exponential rejection, with ``log1p``) or the wedge (``exp``).

The tables are built here by the construction (:func:`ziggurat_tables`: numpy's, in double
precision), from its two constants, numpy's: the tail's start ``r`` and the layer area ``v``
(which is 4 ulp below the area r f(r) + the tail's integral of this ``r``, 0.004928673233974655:
the construction takes it as given). One value of numpy's table is not the construction's
correctly rounded one: exp(-x_38^2 / 2), whose exact value lies 0.0017 ulp from halfway
between two doubles, was rounded up where a correctly rounded exp (this machine's) rounds
down; and every layer below depends on it through the recursion. :data:`NEAR_TIES` names it
and the construction rounds it as numpy's did (the test checks that it is such a near tie,
and that without it the 37 layers below take other widths, by up to 76 ulp, and some of
numpy's numbers are missed). Every other f(x_i) is the correctly rounded exp (the test holds
them to 60-digit decimals): the platform's ``math.exp`` and ``math.log`` (glibc's here) build
numpy's table.
"""

import math

import numpy as np

_U64 = np.uint64
_ZERO, _ONE, _EIGHT, _S11, _S32 = _U64(0), _U64(1), _U64(8), _U64(11), _U64(32)
_MAX = _U64(0xFFFFFFFFFFFFFFFF)
_LOW32 = _U64(0xFFFFFFFF)
_LOW8 = _U64(0xFF)
_MANTISSA = _U64(0x000FFFFFFFFFFFFF)  # 52 bits

#: Philox4x64's round multipliers and Weyl key increments (Random123's constants).
MULTIPLIER_0, MULTIPLIER_1 = _U64(0xD2E7470EE14C6C93), _U64(0xCA5A826395121157)
WEYL_0, WEYL_1 = _U64(0x9E3779B97F4A7C15), _U64(0xBB67AE8584CAA73B)
ROUNDS = 10

#: A stream's state, one uint64 array: counter (4 words), key (2), buffer (4), the buffer's
#: position (4: empty).
COUNTER, KEY, BUFFER, POSITION = 0, 4, 6, 10
STATE_WORDS = 11
_BUFFER, _EMPTY = _U64(BUFFER), _U64(4)

#: The ziggurat's constants: the start of the tail and the area of each of the 256 layers.
TAIL_START = 3.6541528853610088
LAYER_AREA = 0.0049286732339746519
LAYERS = 256
#: Layers ``i`` whose exp(-x_i^2 / 2) numpy's table rounds the other way from a correctly
#: rounded exp, by ulps (a near tie: see the module's text).
NEAR_TIES = {38: 1}


def ziggurat_tables(r: float = TAIL_START, v: float = LAYER_AREA, near_ties=None):
    """``(ki, wi, fi)``: the ziggurat's tables of layers 0 to 255, built in double precision.

    x_255 = r; x_(i-1) = f^-1(f(x_i) + v / x_i) down to x_1, x_0 = 0 (the top), with
    f(x) = exp(-x^2/2). Layer ``i`` > 0 is the box from 0 to x_i (width ``wi`` = x_i / 2^52
    per unit of the 52-bit abscissa) over f(x_i) (``fi``) to f(x_(i-1)); its core, under
    the curve everywhere, is the share x_(i-1) / x_i of it (``ki``, of 2^52). The base
    (``i`` = 0) is the box of width v / f(r), its core the share r f(r) / v, beyond which
    the tail lies. ``near_ties`` (default :data:`NEAR_TIES`): f(x_i) moved by so many ulps.
    """
    near_ties = NEAR_TIES if near_ties is None else near_ties

    def f(x):
        return math.exp(-0.5 * x * x)

    x = [0.0] * LAYERS
    fx = [1.0] * LAYERS
    x[-1] = r
    for i in range(LAYERS - 1, 0, -1):
        fx[i] = f(x[i])
        for _ in range(near_ties.get(i, 0)):
            fx[i] = math.nextafter(fx[i], math.inf)
        if i > 1:
            x[i - 1] = math.sqrt(-2.0 * math.log(fx[i] + v / x[i]))
    scale = 2.0**52
    ki = np.zeros(LAYERS, dtype=np.uint64)
    ki[1:] = [round(x[i - 1] / x[i] * scale) for i in range(1, LAYERS)]
    ki[0] = round(r * f(r) / v * scale)
    wi = np.array(x) / scale
    wi[0] = v / f(r) / scale
    return ki, wi, np.array(fx)


KI, WI, FI = ziggurat_tables()
INVERSE_TAIL_START = 1.0 / TAIL_START


def wrapping_add(a, b):
    """``(a + b) mod 2^64`` of two uint64, without an overflowing sum."""
    room = _MAX - b
    return a + b if a <= room else a - room - _ONE


def multiply_wide(a, b):
    """``(high, low)``: the two 64-bit words of the 128-bit product ``a b`` (uint64).

    By 32-bit halves: each partial product fits 64 bits, and so does the middle sum
    (at most (2^32 - 1)^2 + 2 (2^32 - 1) = 2^64 - 1).
    """
    a_high, a_low = a >> _S32, a & _LOW32
    b_high, b_low = b >> _S32, b & _LOW32
    low_low = a_low * b_low
    high_low = a_high * b_low
    middle = (low_low >> _S32) + (high_low & _LOW32) + a_low * b_high
    high = a_high * b_high + (high_low >> _S32) + (middle >> _S32)
    return high, ((middle & _LOW32) << _S32) | (low_low & _LOW32)


def philox_block(state) -> None:
    """The buffer of ``state`` (:data:`STATE_WORDS`): Philox4x64-10 of its counter and key."""
    c0, c1, c2, c3 = state[COUNTER], state[COUNTER + 1], state[COUNTER + 2], state[COUNTER + 3]
    k0, k1 = state[KEY], state[KEY + 1]
    for round_ in range(ROUNDS):
        if round_ > 0:
            k0, k1 = wrapping_add(k0, WEYL_0), wrapping_add(k1, WEYL_1)
        high0, low0 = multiply_wide(MULTIPLIER_0, c0)
        high1, low1 = multiply_wide(MULTIPLIER_1, c2)
        c0, c1, c2, c3 = high1 ^ c1 ^ k0, low1, high0 ^ c3 ^ k1, low0
    state[BUFFER], state[BUFFER + 1], state[BUFFER + 2], state[BUFFER + 3] = c0, c1, c2, c3


def next_uint64(state):
    """The next 64 bits of the stream ``state``: from its buffer, or a new block when empty."""
    position = state[POSITION]
    if position < _EMPTY:
        state[POSITION] = position + _ONE
        return state[_BUFFER + position]
    for word in range(COUNTER, COUNTER + 4):  # the counter plus one, carried
        if state[word] != _MAX:
            state[word] = state[word] + _ONE
            break
        state[word] = _ZERO
    philox_block(state)
    state[POSITION] = _ONE
    return state[BUFFER]


def next_double(state) -> float:
    """A uniform double in [0, 1) of the stream: its next 53 bits over 2^53."""
    return np.float64(next_uint64(state) >> _S11) * (1.0 / 9007199254740992.0)


def standard_normal(state) -> float:
    """The next standard normal of the stream ``state`` (numpy's ziggurat)."""
    while True:
        bits = next_uint64(state)
        layer = bits & _LOW8
        bits = bits >> _EIGHT
        abscissa = (bits >> _ONE) & _MANTISSA
        x = np.float64(abscissa) * WI[layer]
        if bits & _ONE:
            x = -x
        if abscissa < KI[layer]:
            return x  # in the layer's core: most draws
        if layer == _ZERO:  # the tail beyond r
            while True:
                xx = -INVERSE_TAIL_START * math.log1p(-next_double(state))
                yy = -math.log1p(-next_double(state))
                if yy + yy > xx * xx:
                    if (abscissa >> _EIGHT) & _ONE:
                        return -(TAIL_START + xx)
                    return TAIL_START + xx
        else:  # the wedge above the core
            u = next_double(state)
            if (FI[layer - _ONE] - FI[layer]) * u + FI[layer] < math.exp(-0.5 * x * x):
                return x


def philox_normals(keys, rows, counter, out) -> None:
    """Rows ``rows`` of ``out`` (n, m): the first m standard normals of their streams.

    Stream ``i`` is ``Generator(Philox(key=keys[i], counter=counter))``: ``keys`` (n, 2)
    uint64 (a key's low word first), ``counter`` (4,) uint64 (the low word first), the
    buffer empty; ``rows`` int64.
    """
    state = np.empty(STATE_WORDS, dtype=np.uint64)
    for i in rows:
        for word in range(4):
            state[COUNTER + word] = counter[word]
        state[KEY], state[KEY + 1] = keys[i, 0], keys[i, 1]
        state[POSITION] = _EMPTY
        for j in range(out.shape[1]):
            out[i, j] = standard_normal(state)


#: The functions :mod:`.compiled` compiles, callees first.
COMPILED = ('wrapping_add', 'multiply_wide', 'philox_block', 'next_uint64', 'next_double')
COMPILED += ('standard_normal', 'philox_normals')
