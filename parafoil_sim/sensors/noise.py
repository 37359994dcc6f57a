"""Sensor noise: white Gaussian, keyed by a seed and the tick index, independent of timing.

Off by default. When on, white Gaussian noise of the given standard deviations on the
accelerometer, gyro, pressure, GNSS position and velocity and the magnetometer, drawn from a
counter-based generator (Philox) keyed by ``noise_seed`` with the tick index as counter: the
same seed and the same tick give the same numbers, whatever the timing. Truth (riser force)
never has noise.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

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
        self._bits = np.random.Philox(key=self.seed)
        self._generator = np.random.Generator(self._bits)
        state = self._bits.state
        # An empty buffer (buffer_pos 4): the first draw after a move uses the new counter.
        self._state = {**state, 'buffer_pos': 4, 'has_uint32': 0, 'uinteger': 0}
        self._state['state'] = dict(state['state'])

    def standard_normals(self, tick_index: int) -> np.ndarray:
        """The sixteen unscaled standard normals of one tick.

        The same numbers as ``Generator(Philox(key=seed, counter=tick_index << 128))``; the
        one generator is moved to that counter instead (12 us, not 46 us, per tick).
        """
        if tick_index < 0:
            raise ValueError(f'tick_index = {tick_index} must be >= 0')
        self._state['state']['counter'] = np.array([0, 0, tick_index, 0], dtype=np.uint64)
        self._bits.state = self._state
        return self._generator.standard_normal(self.COUNT)

    @property
    def scale(self) -> np.ndarray:
        """The sixteen standard deviations, in the order of the numbers (a copy)."""
        return self._scale.copy()

    def draw(self, tick_index: int) -> NoiseDraw:
        """The scaled noise of one tick."""
        return NoiseDraw.of((self.standard_normals(tick_index) * self._scale).tolist())
