"""Sensor noise: white Gaussian, keyed by a seed and the tick index, independent of timing.

Off by default. When on, white Gaussian noise of the given standard deviations on the
accelerometer, gyro, pressure, GNSS position and velocity and the magnetometer, drawn from a
counter-based generator (Philox) keyed by ``noise_seed`` with the tick index as counter: the
same seed and the same tick give the same numbers, whatever the timing. Truth (riser force)
never has noise.

The numbers are numpy's (``Generator(Philox(...)).standard_normal``, to the bit), drawn by
the compiled :func:`parafoil_sim.model.philox_normals.philox_normals`: one call a tick for
one drop (:meth:`SensorNoise.standard_normals`) or for many (:func:`tick_normals`, the
lockstep loop's).
"""

from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np

from ..model import compiled

#: Where each instrument's noise lies among a tick's sixteen numbers (:class:`SensorNoise`):
#: accelerometer 0 to 2, gyro 3 to 5, then these.
PRESSURE, EAST, NORTH, UP = 6, 7, 8, 9
VELOCITY_EAST, VELOCITY_NORTH, VELOCITY_UP = 10, 11, 12
FIELD_X, FIELD_Y, FIELD_Z = 13, 14, 15


@dataclass(frozen=True)
class NoiseSigmas:
    """Standard deviations of the sensor noise."""

    accel_mps2: float
    gyro_radps: float
    pressure_pa: float
    horizontal_m: float
    vertical_m: float
    velocity_mps: float = 0.0
    magnetic_ut: float = 0.0


class NoiseDraw(NamedTuple):
    """The noise of one tick, already scaled: add it to the truth.

    A named tuple, as the telemetry's samples: one is built per tick of a noisy drop.
    """

    accel_mps2: tuple[float, float, float]
    gyro_radps: tuple[float, float, float]
    pressure_pa: float
    east_m: float
    north_m: float
    up_m: float
    velocity_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    magnetic_field_ut: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def of(cls, n) -> 'NoiseDraw':
        """The draw of a tick's sixteen scaled numbers ``n``.

        ``n`` a list, or sixteen rows of arrays: many drops' draws at once, each field then an
        array.
        """
        return cls(
            accel_mps2=(n[0], n[1], n[2]),
            gyro_radps=(n[3], n[4], n[5]),
            pressure_pa=n[PRESSURE],
            east_m=n[EAST],
            north_m=n[NORTH],
            up_m=n[UP],
            velocity_mps=(n[VELOCITY_EAST], n[VELOCITY_NORTH], n[VELOCITY_UP]),
            magnetic_field_ut=(n[FIELD_X], n[FIELD_Y], n[FIELD_Z]),
        )


#: The largest seed plus one: a Philox key is two 64-bit words.
SEED_END = 2**128
_LOW_WORD = 2**64 - 1
_FIRST_ROW = np.zeros(1, dtype=np.int64)


def seed_key(seed: int) -> tuple[int, int]:
    """The Philox key of ``seed`` (its two 64-bit words, the low one first), as numpy's."""
    if not 0 <= seed < SEED_END:
        raise ValueError(f'seed = {seed} must be in [0, 2^128)')
    return seed & _LOW_WORD, seed >> 64


def tick_normals(
    keys: np.ndarray,
    rows: np.ndarray,
    tick_index: int,
    out: np.ndarray,
    engine: Optional[compiled.Engine] = None,
) -> None:
    """Rows ``rows`` of ``out``: the standard normals of tick ``tick_index``, one call.

    Row ``i`` of ``out`` (n, :attr:`SensorNoise.COUNT` float) takes the numbers of the seed
    whose key is row ``i`` of ``keys`` (n, 2 uint64, :func:`seed_key`), as
    :meth:`SensorNoise.standard_normals` of that seed; ``rows`` int64. ``engine`` the
    generator's (default the compiled one).
    """
    if tick_index < 0:
        raise ValueError(f'tick_index = {tick_index} must be >= 0')
    counter = np.zeros(4, dtype=np.uint64)
    counter[2] = tick_index  # the tick is the third word: tick_index << 128
    engine = compiled.engine() if engine is None else engine
    engine.philox_normals(keys, rows, counter, out)


class SensorNoise:
    """White Gaussian noise keyed by (seed, tick index), independent of timing.

    Each tick draws sixteen standard normals from a Philox generator with key ``seed`` and
    counter ``tick_index << 128`` (the third 64-bit word): ticks are 2^128 counter steps
    apart, far more than sixteen normals use, so no two ticks share a number. The first ten
    are those of the first telemetry (accelerometer, gyro, pressure, GNSS position), so their
    noise is what it was; GNSS velocity (east, north, up) and magnetometer (x, y, z) follow.
    """

    COUNT = 16

    def __init__(self, seed: int, sigmas: NoiseSigmas) -> None:
        self.seed = int(seed)
        self.sigmas = sigmas
        self._scale = np.array(
            [sigmas.accel_mps2] * 3
            + [sigmas.gyro_radps] * 3
            + [sigmas.pressure_pa, sigmas.horizontal_m, sigmas.horizontal_m, sigmas.vertical_m]
            + [sigmas.velocity_mps] * 3
            + [sigmas.magnetic_ut] * 3
        )
        self._key = np.array([seed_key(self.seed)], dtype=np.uint64)

    @property
    def key(self) -> np.ndarray:
        """The seed's Philox key as a row of :func:`tick_normals`' ``keys`` (a copy)."""
        return self._key[0].copy()

    def standard_normals(self, tick_index: int) -> np.ndarray:
        """The sixteen unscaled standard normals of one tick.

        The same numbers as ``Generator(Philox(key=seed, counter=tick_index << 128))
        .standard_normal(16)`` (:func:`tick_normals` for this seed alone).
        """
        out = np.empty((1, self.COUNT))
        tick_normals(self._key, _FIRST_ROW, tick_index, out)
        return out[0]

    @property
    def scale(self) -> np.ndarray:
        """The sixteen standard deviations, in the order of the numbers (a copy)."""
        return self._scale.copy()

    def draw(self, tick_index: int) -> NoiseDraw:
        """The scaled noise of one tick."""
        return NoiseDraw.of((self.standard_normals(tick_index) * self._scale).tolist())
