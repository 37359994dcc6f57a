"""What the instruments on the load read: specific force, body rate, static pressure, fix.

Pure (math and numpy, no rclpy): :class:`Telemetry` turns one state of the model
(:class:`~parafoil_sim.model.stepper.DropSample`) into one :class:`TelemetrySample`; the node
only copies its fields into messages and ``simulate_opening --csv`` writes them as columns.

Frames
    ``map``: x along the track through the air mass at deploy (heading ``track_heading_deg``,
    clockwise from north), y to its left, z up. ``parafoil``: x along the velocity through the
    air, z up-normal to it in the vertical plane, y completing a right-handed frame (so y is
    the map's y). With the path angle theta positive below the horizon, the path direction is
    ``(cos theta, 0, -sin theta)`` and the up-normal ``(sin theta, 0, cos theta)`` in ``map``.

Specific force
    What an accelerometer on the point mass reads: the non-gravitational force over the mass,
    the aerodynamic force ``(-D, 0, L) / M`` in ``parafoil`` (drag against the air-relative
    velocity, lift up-normal to it), ``|f| = sqrt(D^2 + L^2) / M``. D and L are
    ``q (CA)_D`` and ``q (CA)_L`` from the 1976 density and the inflation law at the state.

Body rate
    The ``parafoil`` frame turns with the path: its rate is ``dtheta/dt`` about y. From Newton
    (acceleration = f + g) the normal component gives ``v dtheta/dt = g cos theta - L / M``;
    that is kinematics of the point mass, not a second copy of the model.

Wind
    The opening is computed in the air mass. A constant wind is a Galilean change of frame:
    the equations in a frame moving with the air are those of still air, so forces, speeds
    and angles do not change and the ground position gains ``wind * t``.

Position
    Local east-north-up about the deploy point on the WGS 84 ellipsoid: north / (M + h) and
    east / ((N + h) cos lat0) radians, with M and N the meridian and prime-vertical radii at
    the deploy latitude. Over a drop (a few km) this is good to well under a metre.

Noise
    Off by default. When on, white Gaussian noise of the given standard deviations on the
    accelerometer, gyro, pressure and GNSS position, drawn from a counter-based generator
    (Philox) keyed by ``noise_seed`` with the tick index as counter: the same seed and the
    same tick give the same numbers, whatever the timing. Truth (riser force) never has noise.
"""

from dataclasses import dataclass, fields
import math
from typing import Any, Mapping, Optional

import numpy as np

from .atmosphere import density_kgpm3, G0_MPS2, pressure_pa
from .dynamics import aero_areas_m2, DropConstants, Stage
from .parameters import InputError, InputSpec, OpeningInputs
from .stepper import DropSample

#: WGS 84 semi-major axis, m, and first eccentricity squared.
WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3

#: PX4 SITL's default home (Zurich), the point many GNC engineers' tools already show.
DEPLOY_LATITUDE_DEFAULT_DEG = 47.397742
DEPLOY_LONGITUDE_DEFAULT_DEG = 8.545594

#: The numeric telemetry settings, checked like the model inputs (InputSpec).
TELEMETRY_SPECS: tuple[InputSpec, ...] = (
    InputSpec(
        'deploy_latitude_deg',
        DEPLOY_LATITUDE_DEFAULT_DEG,
        -90.0,
        90.0,
        'deg',
        'geodetic latitude at line stretch (default: PX4 SITL home, Zurich)',
        lower_open=True,
        upper_open=True,
    ),
    InputSpec(
        'deploy_longitude_deg',
        DEPLOY_LONGITUDE_DEFAULT_DEG,
        -180.0,
        180.0,
        'deg',
        'longitude at line stretch (default: PX4 SITL home, Zurich)',
    ),
    InputSpec(
        'track_heading_deg',
        0.0,
        0.0,
        360.0,
        'deg',
        'heading of the track through the air at deploy, clockwise from north',
        upper_open=True,
    ),
    InputSpec('wind_east_mps', 0.0, None, None, 'm/s', 'constant wind towards east'),
    InputSpec('wind_north_mps', 0.0, None, None, 'm/s', 'constant wind towards north'),
    InputSpec(
        'imu_accel_noise_mps2', 0.05, 0.0, None, 'm/s^2', 'accelerometer noise std per axis'
    ),
    InputSpec('imu_gyro_noise_radps', 0.005, 0.0, None, 'rad/s', 'gyro noise std per axis'),
    InputSpec('pressure_noise_pa', 10.0, 0.0, None, 'Pa', 'static pressure noise std'),
    InputSpec(
        'gnss_horizontal_noise_m', 2.5, 0.0, None, 'm', 'GNSS noise std, east and north each'
    ),
    InputSpec('gnss_vertical_noise_m', 5.0, 0.0, None, 'm', 'GNSS altitude noise std'),
)
TELEMETRY_SPECS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in TELEMETRY_SPECS}
SENSOR_NOISE_DEFAULT = False
NOISE_SEED_DEFAULT = 0
#: noise_seed is a non-negative ROS integer parameter (int64).
NOISE_SEED_MAX = 2**63 - 1


def _default(name: str) -> float:
    return TELEMETRY_SPECS_BY_NAME[name].default


@dataclass(frozen=True)
class TelemetrySettings:
    """Deploy point, heading, wind and sensor noise of one drop, validated on construction."""

    deploy_latitude_deg: float = _default('deploy_latitude_deg')
    deploy_longitude_deg: float = _default('deploy_longitude_deg')
    track_heading_deg: float = _default('track_heading_deg')
    wind_east_mps: float = _default('wind_east_mps')
    wind_north_mps: float = _default('wind_north_mps')
    imu_accel_noise_mps2: float = _default('imu_accel_noise_mps2')
    imu_gyro_noise_radps: float = _default('imu_gyro_noise_radps')
    pressure_noise_pa: float = _default('pressure_noise_pa')
    gnss_horizontal_noise_m: float = _default('gnss_horizontal_noise_m')
    gnss_vertical_noise_m: float = _default('gnss_vertical_noise_m')
    sensor_noise: bool = SENSOR_NOISE_DEFAULT
    noise_seed: int = NOISE_SEED_DEFAULT

    def __post_init__(self) -> None:
        for spec in TELEMETRY_SPECS:
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))
        if not isinstance(self.sensor_noise, bool):
            raise InputError(f'sensor_noise = {self.sensor_noise!r} is not a bool')
        seed = self.noise_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= NOISE_SEED_MAX:
            raise InputError(f'noise_seed = {seed!r} is not an integer in [0, 2^63 - 1]')

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'TelemetrySettings':
        """Build from ``{parameter name: value}``; names that are not settings are ignored."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})


@dataclass(frozen=True)
class TelemetrySample:
    """The instruments' truth at one state (no noise). Vectors are in ``parafoil``.

    ``specific_force_*`` and ``riser_force_*`` have no y component (the motion is planar);
    ``east_m``, ``north_m`` are the ground position from the deploy point (with wind drift),
    ``map_x_m``, ``map_y_m`` the same in ``map``; ``ground_velocity_*`` is the velocity over
    ground (air velocity plus wind) in ``parafoil``, the odometry's twist.
    """

    time_s: float
    drag_n: float
    lift_n: float
    specific_force_x_mps2: float
    specific_force_z_mps2: float
    body_rate_y_radps: float
    riser_force_x_n: float
    riser_force_z_n: float
    static_pressure_pa: float
    east_m: float
    north_m: float
    map_x_m: float
    map_y_m: float
    ground_velocity_x_mps: float
    ground_velocity_y_mps: float
    ground_velocity_z_mps: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float

    @property
    def specific_force_mps2(self) -> float:
        """|f| = sqrt(D^2 + L^2) / M, m/s^2."""
        return math.hypot(self.specific_force_x_mps2, self.specific_force_z_mps2)

    @property
    def riser_force_n(self) -> float:
        """|riser force| = m_w |f|, N."""
        return math.hypot(self.riser_force_x_n, self.riser_force_z_n)


#: The telemetry columns of ``simulate_opening --csv`` (fields of :class:`TelemetrySample`).
TELEMETRY_COLUMNS: tuple[str, ...] = (
    'specific_force_x_mps2',
    'specific_force_z_mps2',
    'body_rate_y_radps',
    'riser_force_x_n',
    'riser_force_z_n',
    'static_pressure_pa',
    'east_m',
    'north_m',
    'latitude_deg',
    'longitude_deg',
)


def aero_areas_at_m2(stage: Stage, t_s: float, constants: DropConstants) -> tuple[float, float]:
    """Drag and lift areas of the inflation law at ``t_s`` in ``stage``, m^2.

    The one place this module touches the model's internals (``dynamics.aero_areas_m2``).
    """
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, constants)
    return float(drag_m2), float(lift_m2)


class Telemetry:
    """Turn states of one drop into telemetry samples, and draw its sensor noise.

    Parameters
    ----------
    inputs
        The model inputs of the drop.
    settings
        Deploy point, heading, wind and noise.
    """

    def __init__(self, inputs: OpeningInputs, settings: Optional[TelemetrySettings] = None):
        self.inputs = inputs
        self.settings = settings or TelemetrySettings()
        s = self.settings
        self._constants = DropConstants.from_inputs(inputs)
        self._mass_kg = inputs.total_mass_kg
        self._load_kg = inputs.load_mass_kg
        heading = math.radians(s.track_heading_deg)
        self._sin_psi, self._cos_psi = math.sin(heading), math.cos(heading)
        self._wind_map_mps = (
            self._sin_psi * s.wind_east_mps + self._cos_psi * s.wind_north_mps,
            -self._cos_psi * s.wind_east_mps + self._sin_psi * s.wind_north_mps,
        )
        lat0 = math.radians(s.deploy_latitude_deg)
        w = 1.0 - WGS84_E2 * math.sin(lat0) ** 2
        self._meridian_m = WGS84_A_M * (1.0 - WGS84_E2) / w**1.5
        self._prime_m = WGS84_A_M / math.sqrt(w)
        self._cos_lat0 = math.cos(lat0)
        self._noise = SensorNoise(s.noise_seed, self.sigmas()) if s.sensor_noise else None

    def sigmas(self) -> 'NoiseSigmas':
        """Standard deviations of the settings (used only when sensor_noise is true)."""
        s = self.settings
        return NoiseSigmas(
            s.imu_accel_noise_mps2,
            s.imu_gyro_noise_radps,
            s.pressure_noise_pa,
            s.gnss_horizontal_noise_m,
            s.gnss_vertical_noise_m,
        )

    @property
    def noisy(self) -> bool:
        """True when the sensor topics carry noise."""
        return self._noise is not None

    def sample(self, state: DropSample) -> TelemetrySample:
        """The telemetry truth at one state of the model."""
        t, v, theta, h = state.time_s, state.velocity_mps, state.path_angle_rad, state.altitude_m
        drag_m2, lift_m2 = aero_areas_at_m2(state.stage, t, self._constants)
        q_pa = 0.5 * density_kgpm3(float(h)) * v * v
        drag_n, lift_n = q_pa * drag_m2, q_pa * lift_m2
        fx, fz = -drag_n / self._mass_kg, lift_n / self._mass_kg
        body_rate = (G0_MPS2 * math.cos(theta) - fz) / v
        wind_x, wind_y = self._wind_map_mps
        east, north = self.ground_en_m(t, state.downrange_m)
        lat, lon = self.geodetic_deg(east, north, h)
        sin_t, cos_t = math.sin(theta), math.cos(theta)
        return TelemetrySample(
            time_s=t,
            drag_n=drag_n,
            lift_n=lift_n,
            specific_force_x_mps2=fx,
            specific_force_z_mps2=fz,
            body_rate_y_radps=body_rate,
            riser_force_x_n=self._load_kg * fx,
            riser_force_z_n=self._load_kg * fz,
            static_pressure_pa=float(pressure_pa(float(h))),
            east_m=east,
            north_m=north,
            map_x_m=self._sin_psi * east + self._cos_psi * north,
            map_y_m=-self._cos_psi * east + self._sin_psi * north,
            ground_velocity_x_mps=v + wind_x * cos_t,
            ground_velocity_y_mps=wind_y,
            ground_velocity_z_mps=wind_x * sin_t,
            latitude_deg=lat,
            longitude_deg=lon,
            altitude_m=h,
        )

    def ground_en_m(self, time_s: float, downrange_m: float) -> tuple[float, float]:
        """East and north of the load from the deploy point, m: air track plus wind drift."""
        s = self.settings
        east = downrange_m * self._sin_psi + s.wind_east_mps * time_s
        north = downrange_m * self._cos_psi + s.wind_north_mps * time_s
        return east, north

    def geodetic_deg(self, east_m: float, north_m: float, altitude_m: float):
        """Latitude and longitude, deg, of a local east-north-up offset from the deploy point."""
        s = self.settings
        lat = s.deploy_latitude_deg + math.degrees(north_m / (self._meridian_m + altitude_m))
        lon = s.deploy_longitude_deg + math.degrees(
            east_m / ((self._prime_m + altitude_m) * self._cos_lat0)
        )
        return lat, lon

    def local_en_m(self, latitude_deg: float, longitude_deg: float, altitude_m: float):
        """East and north of a geodetic point from the deploy point, m (geodetic_deg inverted)."""
        s = self.settings
        north = math.radians(latitude_deg - s.deploy_latitude_deg) * (
            self._meridian_m + altitude_m
        )
        east = math.radians(longitude_deg - s.deploy_longitude_deg) * (
            (self._prime_m + altitude_m) * self._cos_lat0
        )
        return east, north

    def noise(self, tick_index: int) -> Optional['NoiseDraw']:
        """The noise of tick ``tick_index`` (None when sensor_noise is off)."""
        return None if self._noise is None else self._noise.draw(tick_index)

    def readings(self, truth: TelemetrySample, tick_index: int) -> 'SensorReadings':
        """What the sensors report at tick ``tick_index``: the truth, plus noise when on."""
        fx, fz = truth.specific_force_x_mps2, truth.specific_force_z_mps2
        rate = truth.body_rate_y_radps
        noise = self.noise(tick_index)
        if noise is None:
            return SensorReadings(
                (fx, 0.0, fz),
                (0.0, rate, 0.0),
                truth.static_pressure_pa,
                truth.latitude_deg,
                truth.longitude_deg,
                truth.altitude_m,
            )
        a, g = noise.accel_mps2, noise.gyro_radps
        lat, lon = self.geodetic_deg(
            truth.east_m + noise.east_m, truth.north_m + noise.north_m, truth.altitude_m
        )
        return SensorReadings(
            (fx + a[0], a[1], fz + a[2]),
            (g[0], rate + g[1], g[2]),
            truth.static_pressure_pa + noise.pressure_pa,
            lat,
            lon,
            truth.altitude_m + noise.up_m,
        )


@dataclass(frozen=True)
class SensorReadings:
    """What the imu, barometer and GNSS report at one tick (noisy when sensor_noise is on)."""

    accel_mps2: tuple[float, float, float]
    gyro_radps: tuple[float, float, float]
    static_pressure_pa: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float


@dataclass(frozen=True)
class NoiseSigmas:
    """Standard deviations of the sensor noise."""

    accel_mps2: float
    gyro_radps: float
    pressure_pa: float
    horizontal_m: float
    vertical_m: float


@dataclass(frozen=True)
class NoiseDraw:
    """The noise of one tick, already scaled: add it to the truth."""

    accel_mps2: tuple[float, float, float]
    gyro_radps: tuple[float, float, float]
    pressure_pa: float
    east_m: float
    north_m: float
    up_m: float


class SensorNoise:
    """White Gaussian noise keyed by (seed, tick index), independent of timing.

    Each tick draws ten standard normals from a Philox generator with key ``seed`` and
    counter ``tick_index << 128`` (the third 64-bit word): ticks are 2^128 counter steps
    apart, far more than ten normals use, so no two ticks share a number.
    """

    COUNT = 10

    def __init__(self, seed: int, sigmas: NoiseSigmas) -> None:
        self.seed = int(seed)
        self.sigmas = sigmas
        self._scale = np.array(
            [sigmas.accel_mps2] * 3
            + [sigmas.gyro_radps] * 3
            + [sigmas.pressure_pa, sigmas.horizontal_m, sigmas.horizontal_m, sigmas.vertical_m]
        )
        self._bits = np.random.Philox(key=self.seed)
        self._generator = np.random.Generator(self._bits)
        state = self._bits.state
        # An empty buffer (buffer_pos 4): the first draw after a move uses the new counter.
        self._state = {**state, 'buffer_pos': 4, 'has_uint32': 0, 'uinteger': 0}
        self._state['state'] = dict(state['state'])

    def standard_normals(self, tick_index: int) -> np.ndarray:
        """The ten unscaled standard normals of one tick.

        The same numbers as ``Generator(Philox(key=seed, counter=tick_index << 128))``; the
        one generator is moved to that counter instead (12 us, not 46 us, per tick).
        """
        if tick_index < 0:
            raise ValueError(f'tick_index = {tick_index} must be >= 0')
        self._state['state']['counter'] = np.array([0, 0, tick_index, 0], dtype=np.uint64)
        self._bits.state = self._state
        return self._generator.standard_normal(self.COUNT)

    def draw(self, tick_index: int) -> NoiseDraw:
        """The scaled noise of one tick."""
        n = (self.standard_normals(tick_index) * self._scale).tolist()
        return NoiseDraw(
            accel_mps2=(n[0], n[1], n[2]),
            gyro_radps=(n[3], n[4], n[5]),
            pressure_pa=n[6],
            east_m=n[7],
            north_m=n[8],
            up_m=n[9],
        )


def telemetry_columns(result: Any, telemetry: Optional[Telemetry] = None) -> dict[str, list]:
    """The :data:`TELEMETRY_COLUMNS` of a solved drop (``solver.DropResult``), row by row.

    Truth only (no noise), at the default deploy point, heading and wind unless ``telemetry``
    says otherwise.
    """
    telemetry = telemetry or Telemetry(result.inputs)
    columns: dict[str, list] = {name: [] for name in TELEMETRY_COLUMNS}
    rows = zip(
        result.time_s,
        result.velocity_mps,
        result.path_angle_rad,
        result.altitude_m,
        result.downrange_m,
        result.acceleration_mps2,
        result.opening_force_n,
        result.stage,
        strict=True,
    )
    for t, v, theta, h, x, accel, force, stage in rows:
        state = DropSample(
            float(t), float(v), float(theta), float(h), float(x), float(accel), float(force),
            Stage(int(stage)), False,
        )  # fmt: skip
        sample = telemetry.sample(state)
        for name in TELEMETRY_COLUMNS:
            columns[name].append(getattr(sample, name))
    return columns
