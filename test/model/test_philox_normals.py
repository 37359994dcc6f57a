"""The compiled Philox normals against numpy's generator, the oracle (it shares no code).

numpy's ``Generator(Philox(key=k, counter=c)).standard_normal(m)`` is the reference: the
compiled :func:`parafoil_sim.model.philox_normals.philox_normals` gives its numbers to the
bit (``np.array_equal``) for keys from 0 to 2^128 - 1, counters with a tick in any word and
counters whose increments carry, and over a million normals in which every layer of the
ziggurat, its tail and its wedge (taken and rejected) are met. The tables' one near tie is
checked to be one (the exact exp to 60 digits), and to be needed.
"""

from decimal import Decimal, getcontext
import math

import numpy as np
import pytest

from parafoil_sim.model import compiled, philox_normals
from parafoil_sim.model.philox_normals import FI, KI, TAIL_START, WI, ziggurat_tables

M64 = 2**64 - 1
SEEDS = [0, 1, 3, 2**32 - 1, 2**32, 2**53 + 1, 2**63 - 1, 2**63, M64, 2**64, 2**100 + 7]
SEEDS += [2**128 - 1] + np.random.default_rng(27).integers(0, 2**63, size=12).tolist()
#: Counters: a tick in the third word (the sensor noise's), in the others, and some whose
#: increments carry (into the second word, through three, and all four wrapping to zero).
COUNTERS = [[0, 0, t, 0] for t in (0, 1, 2, 1000, 2**32, 2**62, 2**63 - 1, 2**63, M64)]
COUNTERS += [[5, 0, 0, 0], [0, 7, 0, 0], [0, 0, 0, 9], [M64 - 1, 0, 3, 0], [M64, 0, 5, 0]]
COUNTERS += [[M64 - 4, M64, M64, 11], [M64, M64, M64, M64], [M64 - 2, M64, M64, M64]]


@pytest.fixture(scope='module')
def engine():
    return compiled.engine()


def keys_of(seeds) -> np.ndarray:
    return np.array([(s & M64, s >> 64) for s in seeds], dtype=np.uint64)


def as_int(counter) -> int:
    """The counter's words, low first, as one integer (numpy takes a list as float)."""
    return sum(word << (64 * k) for k, word in enumerate(counter))


def numpys(seed: int, counter, m: int) -> np.ndarray:
    bits = np.random.Philox(key=seed, counter=as_int(counter))
    return np.random.Generator(bits).standard_normal(m)


def draw(function, seeds, counter, m: int) -> np.ndarray:
    out = np.full((len(seeds), m), np.nan)
    rows = np.arange(len(seeds), dtype=np.int64)
    function(keys_of(seeds), rows, np.array(counter, dtype=np.uint64), out)
    return out


@pytest.mark.parametrize('counter', COUNTERS)
def test_each_stream_is_numpys_to_the_bit(engine, counter):
    # 40 normals use some ten blocks: the carrying counters carry within the stream
    got = draw(engine.philox_normals, SEEDS, counter, 40)
    for seed, row in zip(SEEDS, got, strict=True):
        assert np.array_equal(row, numpys(seed, counter, 40)), (seed, counter)


def test_only_the_rows_asked_are_drawn(engine):
    out = np.full((4, 16), -7.0)
    keys = keys_of([11, 12, 13, 14])
    engine.philox_normals(keys, np.array([3, 1]), np.array([0, 0, 5, 0], dtype=np.uint64), out)
    assert (out[[0, 2]] == -7.0).all()
    for row, seed in ((1, 12), (3, 14)):
        assert np.array_equal(out[row], numpys(seed, [0, 0, 5, 0], 16))


def test_a_million_normals_meet_every_branch_and_are_numpys(engine):
    """20 000 streams of 50: equal to numpy's bitwise, and every branch of the ziggurat met.

    Which branch a stream's first normal took is read from numpy's first raw word of the
    stream (``random_raw``) and the tables: its layer (the low 8 bits), whether it is in the
    layer's core (else the tail, layer 0, or the wedge), and for a wedge whether its x was
    taken (numpy's first normal is that x) or rejected (another draw followed). The tail's
    numbers are those beyond r, |x| > r.
    """
    n, m = 20_000, 50
    seeds = np.random.default_rng(30).integers(0, 2**63, size=n).tolist()
    counter = [0, 0, 123_456_789, 0]
    got = draw(engine.philox_normals, seeds, counter, m)
    expected = np.empty((n, m))
    first_raw = np.empty(n, dtype=np.uint64)
    for k, seed in enumerate(seeds):
        bits = np.random.Philox(key=seed, counter=as_int(counter))
        state = bits.state
        first_raw[k] = bits.random_raw()
        bits.state = state
        expected[k] = np.random.Generator(bits).standard_normal(m)
    assert np.array_equal(got, expected), int(np.sum(got != expected))
    layer = (first_raw & np.uint64(0xFF)).astype(np.int64)
    assert set(layer.tolist()) == set(range(256))  # every layer met
    abscissa = (first_raw >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF)
    x = abscissa.astype(float) * WI[layer]
    x[((first_raw >> np.uint64(8)) & np.uint64(1)) == 1] *= -1.0
    wedge = (abscissa >= KI[layer]) & (layer > 0)
    taken = wedge & (expected[:, 0] == x)
    assert taken.sum() > 0 and (wedge & ~taken).sum() > 0, (taken.sum(), wedge.sum())
    assert (wedge & (layer == 1)).sum() > 0  # the top layer has no core: always its wedge
    tail = np.abs(expected) > TAIL_START
    assert tail.sum() > 100, tail.sum()  # about 0.026 % of normals


def test_the_tables_near_tie_is_one_and_is_needed(monkeypatch):
    """f(x_i) of the table is the correctly rounded exp, but at the near tie of layer 38.

    There numpy's table is one ulp up, the exact value 0.0017 ulp from halfway; without
    that rounding the layers below differ and so do some of numpy's numbers.
    """
    getcontext().prec = 60
    x = WI * 2.0**52
    exact = [Decimal(-0.5 * xi * xi).exp() for xi in x]
    rounded = np.array([float(e) for e in exact])
    assert FI[0] == 1.0
    differ = np.flatnonzero(FI[1:] != rounded[1:]) + 1
    assert differ.tolist() == list(philox_normals.NEAR_TIES) == [38]
    assert FI[38] == math.nextafter(rounded[38], math.inf)
    midpoint = (Decimal(rounded[38]) + Decimal(FI[38])) / 2
    ulp = Decimal(FI[38]) - Decimal(rounded[38])
    assert abs(exact[38] - midpoint) < Decimal('0.01') * ulp
    # the plain definition, on tables without the near tie, misses numpy's numbers
    seeds = list(range(100))
    plain = philox_normals.philox_normals  # the plain definition: reads the tables when run
    assert np.array_equal(
        draw(plain, seeds, [0, 0, 9, 0], 16), [numpys(s, [0, 0, 9, 0], 16) for s in seeds]
    )
    ki, wi, fi = ziggurat_tables(near_ties={})
    assert (wi[1:38] != WI[1:38]).all() and (wi[38:] == WI[38:]).all()
    monkeypatch.setattr(philox_normals, 'KI', ki)
    monkeypatch.setattr(philox_normals, 'WI', wi)
    monkeypatch.setattr(philox_normals, 'FI', fi)
    untied = draw(plain, seeds, [0, 0, 9, 0], 16)
    assert not np.array_equal(untied, [numpys(s, [0, 0, 9, 0], 16) for s in seeds])
