"""SensorNoise and the lockstep's tick_normals against numpy's Philox, the oracle.

``SensorNoise(seed).standard_normals(tick)`` promises ``Generator(Philox(key=seed,
counter=tick << 128)).standard_normal(16)``; :func:`tick_normals` the same numbers for many
seeds in one call (only the rows asked). Seeds and ticks out of range are refused.
"""

import numpy as np
import pytest

from parafoil_sim.sensors.noise import NoiseSigmas, seed_key, SensorNoise, tick_normals

SIGMAS = NoiseSigmas(0.05, 0.002, 5.0, 2.5, 5.0, 0.1, 0.5)
SEEDS = (0, 1, 3, 2**31, 2**63 - 1, 2**64 + 5, 2**128 - 1)
TICKS = (0, 1, 2, 9999, 2**32 + 1, 2**63 - 1, 2**63, 2**64 - 1)


def numpys(seed: int, tick: int) -> np.ndarray:
    return np.random.Generator(np.random.Philox(key=seed, counter=tick << 128)).standard_normal(16)


@pytest.mark.parametrize('seed', SEEDS)
def test_standard_normals_are_numpys(seed):
    noise = SensorNoise(seed, SIGMAS)
    for tick in TICKS:
        assert np.array_equal(noise.standard_normals(tick), numpys(seed, tick)), tick
    scaled = noise.standard_normals(7) * noise.scale
    assert noise.draw(7).pressure_pa == scaled[6] and noise.draw(7).up_m == scaled[9]


def test_tick_normals_draws_the_rows_asked_for_each_seed():
    seeds = [5, 2**63 - 2, 0, 77, 2**40]
    keys = np.array([seed_key(s) for s in seeds], dtype=np.uint64)
    out = np.full((len(seeds), SensorNoise.COUNT), -1.0)
    tick_normals(keys, np.array([0, 1, 3]), 2**62 + 3, out)
    for row in (0, 1, 3):
        assert np.array_equal(
            out[row], SensorNoise(seeds[row], SIGMAS).standard_normals(2**62 + 3)
        )
        assert np.array_equal(out[row], numpys(seeds[row], 2**62 + 3))
    assert (out[[2, 4]] == -1.0).all()
    assert np.array_equal(SensorNoise(2**64 + 5, SIGMAS).key, [5, 1])


@pytest.mark.parametrize('seed', (-1, 2**128))
def test_a_seed_out_of_range_is_refused(seed):
    with pytest.raises(ValueError, match=r'seed = .* must be in \[0, 2\^128\)'):
        SensorNoise(seed, SIGMAS)


def test_a_negative_tick_is_refused():
    with pytest.raises(ValueError, match='tick_index = -1 must be >= 0'):
        SensorNoise(1, SIGMAS).standard_normals(-1)
