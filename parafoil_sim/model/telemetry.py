"""What the instruments on the load read: specific force, body rate, pressure, fix, compass.

Pure (math and numpy, no rclpy): :class:`Telemetry` turns one state of the model
(:class:`~parafoil_sim.model.stepper.DropSample`) into one :class:`TelemetrySample`; the node
only copies its fields into messages and ``simulate_opening --csv`` writes them as columns.

Frames
    ``map``: east-north-up (REP 103) about the deploy point, z the altitude. ``parafoil``:
    the body frame, FLU: x along the velocity through the air, y to the left, z up; it is
    ``map`` rotated by the heading (yaw ``pi/2 - psi`` about z, psi clockwise from north),
    then the path angle theta about y (positive turns x downwards), then the bank phi about x
    (positive: right wing down). Lift lies along ``parafoil`` z at any bank.

Specific force
    What an accelerometer on the point mass reads: the non-gravitational force over the mass,
    the aerodynamic force ``(-D, 0, L) / M`` in ``parafoil`` (drag against the air-relative
    velocity, lift along body z), ``|f| = sqrt(D^2 + L^2) / M``. D and L are ``q (CA)_D``
    and ``q (CA)_L`` from the 1976 density, the inflation law and the brakes at the state.

Body rate
    The ``parafoil`` frame turns with the heading, the path and the bank. From the Euler
    rates of the yaw-pitch-roll sequence above (``dpsi/dt``, ``dtheta/dt``, ``dphi/dt`` of
    the model at the state)::

        p = dphi/dt + dpsi/dt sin(theta)
        q = dtheta/dt cos(phi) - dpsi/dt cos(theta) sin(phi)
        r = -dtheta/dt sin(phi) - dpsi/dt cos(theta) cos(phi)

    At zero bank and a constant heading this is today's path-angle rate about y.

Wind
    The opening is computed in the air mass. A constant wind is a Galilean change of frame:
    the equations in a frame moving with the air are those of still air, so forces, speeds
    and angles do not change and the ground position gains ``wind * t``.

Position
    Local east-north-up about the deploy point on the WGS 84 ellipsoid: north / (M + h) and
    east / ((N + h) cos lat0) radians, with M and N the meridian and prime-vertical radii at
    the deploy latitude. Over a drop (a few km) this is good to well under a metre.

GNSS velocity
    The velocity over ground in ``map`` (ENU): the air velocity ``v`` along the heading and
    the path angle plus the wind at the altitude, ``(v cos(theta) sin(psi) + w_E,
    v cos(theta) cos(psi) + w_N, -v sin(theta))``; the time derivative of the ground
    position, so of the fix.

Magnetometer
    A constant local field (no crustal anomaly, no change over the drop): declination D
    (clockwise from true north, east positive), inclination I (below the horizon, positive
    in the northern hemisphere) and total intensity F give, in ENU,
    ``(F cos(I) sin(D), F cos(I) cos(D), -F sin(I))``; the magnetometer reads that vector in
    the banked ``parafoil`` frame (the rows of :func:`body_axes` dotted into it). The
    defaults are the field at PX4 SITL's home (the default deploy point).

Noise
    Off by default. When on, white Gaussian noise of the given standard deviations on the
    accelerometer, gyro, pressure, GNSS position and velocity and the magnetometer, drawn
    from a counter-based generator (Philox) keyed by ``noise_seed`` with the tick index as
    counter: the same seed and the same tick give the same numbers, whatever the timing.
    Truth (riser force) never has noise.
"""

from dataclasses import dataclass, fields
import math
from typing import Any, Iterable, Mapping, Optional

import numpy as np

from .atmosphere import pressure_pa
from .dynamics import aero_forces_n, DropConstants, snatch_tension_n, SnatchConstants
from .guided import (
    brake_effect,
    guided_slopes,
    GuidedInputs,
    GuidedSample,
    wind_at,
    wind_layer,
)
from .parameters import InputError, InputSpec, OpeningInputs
from .stepper import DropSample

#: WGS 84 semi-major axis, m, and first eccentricity squared.
WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3

#: PX4 SITL's default home (Zurich), the point many GNC engineers' tools already show.
DEPLOY_LATITUDE_DEFAULT_DEG = 47.397742
DEPLOY_LONGITUDE_DEFAULT_DEG = 8.545594

#: The local magnetic field at the default deploy point (PX4 SITL's home, 0.5 km above the
#: ellipsoid) at epoch 2026.0: WMM2025 gives declination 3.55 deg E, inclination 63.52 deg,
#: 48.36 uT (pygeomag 1.1.0) and IGRF-14 3.54 deg, 63.50 deg, 48.35 uT (ppigrf 2.1.0). The
#: declination grows by about 0.12 deg a year there.
MAGNETIC_DECLINATION_DEFAULT_DEG = 3.5
MAGNETIC_INCLINATION_DEFAULT_DEG = 63.5
MAGNETIC_FIELD_DEFAULT_UT = 48.4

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
    # A u-blox M8 or M9 receiver states 0.05 m/s velocity accuracy (50 %); 0.1 m/s per axis is
    # of that order with margin for a swinging load.
    InputSpec(
        'gnss_velocity_noise_mps',
        0.1,
        0.0,
        None,
        'm/s',
        'GNSS velocity noise std, east, north and up each',
    ),
    # Declination is an angle of the compass: (-180, 180] names each direction once.
    InputSpec(
        'magnetic_declination_deg',
        MAGNETIC_DECLINATION_DEFAULT_DEG,
        -180.0,
        180.0,
        'deg',
        'magnetic declination, east of true north positive (default: WMM2025 at PX4 SITL home)',
        lower_open=True,
    ),
    # Inclination (dip) is -90 deg at the south magnetic pole, +90 deg at the north one.
    InputSpec(
        'magnetic_inclination_deg',
        MAGNETIC_INCLINATION_DEFAULT_DEG,
        -90.0,
        90.0,
        'deg',
        'magnetic inclination below the horizon, north positive (default: WMM2025 at PX4 SITL'
        ' home)',
    ),
    # The main field at the Earth's surface spans about 22 uT (South Atlantic) to 67 uT (near
    # the south magnetic pole) in WMM2025; a drop is within a few km of the surface.
    InputSpec(
        'magnetic_field_ut',
        MAGNETIC_FIELD_DEFAULT_UT,
        20.0,
        70.0,
        'uT',
        'total intensity of the magnetic field (default: WMM2025 at PX4 SITL home)',
    ),
    # A MEMS magnetometer (LIS3MDL: 3.2 to 4.1 mgauss RMS, 0.3 to 0.4 uT, at +-4 gauss).
    InputSpec('mag_noise_ut', 0.4, 0.0, None, 'uT', 'magnetometer noise std per axis'),
)
#: The landing target: latitude and longitude, NaN (the default) for none. Not in
#: TELEMETRY_SPECS: NaN is a value here, and the bounds hold only for a set target.
TARGET_SPECS: tuple[InputSpec, ...] = (
    InputSpec(
        'target_latitude_deg',
        math.nan,
        -90.0,
        90.0,
        'deg',
        'latitude of the landing target (NaN: no target)',
        lower_open=True,
        upper_open=True,
    ),
    InputSpec(
        'target_longitude_deg',
        math.nan,
        -180.0,
        180.0,
        'deg',
        'longitude of the landing target (NaN: no target)',
    ),
)
TARGET_SPECS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in TARGET_SPECS}


def check_target_value(spec: InputSpec, value: float) -> float:
    """A target coordinate: NaN (no target) or a number within the spec's bound."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isnan(value):
        return math.nan
    return spec.check(value)


def landing_target(
    latitude_deg: float = math.nan, longitude_deg: float = math.nan
) -> Optional[tuple[float, float]]:
    """``(latitude, longitude)`` of the target, or None when both are NaN (no target).

    Raises
    ------
    InputError
        One coordinate set and the other NaN, or a coordinate outside its bound.
    """
    lat_spec, lon_spec = TARGET_SPECS
    lat = check_target_value(lat_spec, latitude_deg)
    lon = check_target_value(lon_spec, longitude_deg)
    if math.isnan(lat) and math.isnan(lon):
        return None
    if math.isnan(lat) or math.isnan(lon):
        unset = lat_spec.name if math.isnan(lat) else lon_spec.name
        raise InputError(
            f'a landing target needs both target_latitude_deg and target_longitude_deg;'
            f' {unset} is NaN (unset)'
        )
    return lat, lon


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
    gnss_velocity_noise_mps: float = _default('gnss_velocity_noise_mps')
    magnetic_declination_deg: float = _default('magnetic_declination_deg')
    magnetic_inclination_deg: float = _default('magnetic_inclination_deg')
    magnetic_field_ut: float = _default('magnetic_field_ut')
    mag_noise_ut: float = _default('mag_noise_ut')
    sensor_noise: bool = SENSOR_NOISE_DEFAULT
    noise_seed: int = NOISE_SEED_DEFAULT
    #: The landing target (NaN, NaN: none); see :attr:`target`.
    target_latitude_deg: float = math.nan
    target_longitude_deg: float = math.nan

    def __post_init__(self) -> None:
        for spec in TELEMETRY_SPECS:
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))
        target = landing_target(self.target_latitude_deg, self.target_longitude_deg)
        lat, lon = target if target is not None else (math.nan, math.nan)
        object.__setattr__(self, 'target_latitude_deg', lat)
        object.__setattr__(self, 'target_longitude_deg', lon)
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

    @property
    def target(self) -> Optional[tuple[float, float]]:
        """``(latitude, longitude)`` of the landing target, deg, or None."""
        if math.isnan(self.target_latitude_deg):
            return None
        return self.target_latitude_deg, self.target_longitude_deg

    def magnetic_field_enu_ut(self) -> tuple[float, float, float]:
        """The local magnetic field in ``map`` (ENU), uT (:func:`magnetic_field_enu_ut`)."""
        return magnetic_field_enu_ut(
            self.magnetic_declination_deg, self.magnetic_inclination_deg, self.magnetic_field_ut
        )


@dataclass(frozen=True)
class TelemetrySample:
    """The instruments' truth at one state (no noise). Vectors are in ``parafoil``.

    ``specific_force_*`` and ``riser_force_*`` have no y component (drag along -x, lift
    along z of the banked body); ``east_m``, ``north_m`` are the ground position from the
    deploy point (with wind drift), ``map_x_m``, ``map_y_m`` the same in ``map`` (ENU: the
    same numbers); ``ground_velocity_x/y/z`` is the velocity over ground (air velocity plus
    wind) in ``parafoil``, the odometry's twist, and ``ground_velocity_east/north/up`` the
    same in ``map``; ``orientation_xyzw`` is ``parafoil`` in ``map``.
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
    body_rate_x_radps: float = 0.0
    body_rate_z_radps: float = 0.0
    heading_deg: float = 0.0
    bank_deg: float = 0.0
    ground_velocity_east_mps: float = 0.0
    ground_velocity_north_mps: float = 0.0
    ground_velocity_up_mps: float = 0.0
    orientation_xyzw: tuple = (0.0, 0.0, 0.0, 1.0)
    left_brake: float = 0.0
    right_brake: float = 0.0
    #: What a magnetometer on the load reads, in ``parafoil``, uT.
    magnetic_field_ut: tuple = (0.0, 0.0, 0.0)

    @property
    def ground_velocity_enu_mps(self) -> tuple[float, float, float]:
        """The velocity over ground in ``map`` (east, north, up), m/s."""
        return (
            self.ground_velocity_east_mps,
            self.ground_velocity_north_mps,
            self.ground_velocity_up_mps,
        )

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


class Telemetry:
    """Turn states of one drop into telemetry samples, and draw its sensor noise.

    Parameters
    ----------
    inputs
        The model inputs of the drop.
    settings
        Deploy point, heading, wind and noise.
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        settings: Optional[TelemetrySettings] = None,
        guided: Optional[GuidedInputs] = None,
    ):
        self.inputs = inputs
        self.settings = settings or TelemetrySettings()
        s = self.settings
        self.guided = guided or GuidedInputs(
            track_heading_deg=s.track_heading_deg,
            wind_east_mps=s.wind_east_mps,
            wind_north_mps=s.wind_north_mps,
        )
        self._g = self.guided.constants(inputs)
        self._constants = DropConstants.from_inputs(inputs)
        self._snatch = SnatchConstants.from_inputs(inputs)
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
        self._field_enu_ut = s.magnetic_field_enu_ut()

    def sigmas(self) -> 'NoiseSigmas':
        """Standard deviations of the settings (used only when sensor_noise is true)."""
        s = self.settings
        return NoiseSigmas(
            s.imu_accel_noise_mps2,
            s.imu_gyro_noise_radps,
            s.pressure_noise_pa,
            s.gnss_horizontal_noise_m,
            s.gnss_vertical_noise_m,
            s.gnss_velocity_noise_mps,
            s.mag_noise_ut,
        )

    @property
    def noisy(self) -> bool:
        """True when the sensor topics carry noise."""
        return self._noise is not None

    def guided_sample(self, state: DropSample) -> GuidedSample:
        """A vertical-plane state (today's solver and stepper) as a guided one.

        Heading ``track_heading_deg``, no bank, no brakes, the ground position the air track
        plus the constant wind's drift.
        """
        east, north = self.ground_en_m(state.time_s, state.downrange_m)
        return GuidedSample(
            time_s=state.time_s,
            velocity_mps=state.velocity_mps,
            path_angle_rad=state.path_angle_rad,
            heading_rad=math.atan2(self._sin_psi, self._cos_psi),
            altitude_m=state.altitude_m,
            east_m=east,
            north_m=north,
            bank_rad=0.0,
            downrange_m=state.downrange_m,
            acceleration_mps2=state.acceleration_mps2,
            opening_force_n=state.opening_force_n,
            stage=state.stage,
            landed=state.landed,
            left_brake=0.0,
            right_brake=0.0,
        )

    def sample(self, state) -> TelemetrySample:
        """The telemetry truth at one state of the model.

        A :class:`GuidedSample`, or a vertical-plane :class:`DropSample` (see
        :meth:`guided_sample`).
        """
        if not isinstance(state, GuidedSample):
            state = self.guided_sample(state)
        c, g = self._constants, self._g
        t, v, theta, h = state.time_s, state.velocity_mps, state.path_angle_rad, state.altitude_m
        psi, phi = state.heading_rad, state.bank_rad
        left, right = state.left_brake, state.right_brake
        stage = int(state.stage)
        _, drag_factor, lift_factor = brake_effect(stage, left, right, g)
        u, w = v * math.cos(theta), v * math.sin(theta)
        drag_n, lift_n = aero_forces_n(stage, t, u, w, float(h), c)
        drag_n, lift_n = drag_n * drag_factor, lift_n * lift_factor
        drag, lift = drag_n / self._mass_kg, lift_n / self._mass_kg
        fx, fz = -drag, lift
        y = (v, theta, psi, float(h), state.east_m, state.north_m, phi, state.downrange_m)
        layer = wind_layer(float(h), -v * math.sin(theta), g)
        _, dtheta, dpsi, _, _, _, dphi, _ = guided_slopes(stage, layer, t, y, c, g, left, right)
        sin_t, cos_t = math.sin(theta), math.cos(theta)
        sin_f, cos_f = math.sin(phi), math.cos(phi)
        sin_p, cos_p = math.sin(psi), math.cos(psi)
        rate_x = dphi + dpsi * sin_t
        rate_y = dtheta * cos_f - dpsi * cos_t * sin_f
        rate_z = -dtheta * sin_f - dpsi * cos_t * cos_f
        w_e, w_n, _, _ = wind_at(float(h), layer, g)
        ground = (v * cos_t * sin_p + w_e, v * cos_t * cos_p + w_n, -v * sin_t)
        body = body_axes(psi, theta, phi)
        wind = (w_e, w_n, 0.0)  # in parafoil: the airspeed along x plus the wind's components
        east, north = state.east_m, state.north_m
        lat, lon = self.geodetic_deg(east, north, h)
        # the snatch's tension adds along the risers (1 exactly without one, or after it)
        riser_scale = 1.0
        tension_n = snatch_tension_n(t, self._snatch)
        if tension_n > 0.0:
            riser_scale += tension_n / (self._load_kg * math.hypot(fx, fz))
        return TelemetrySample(
            time_s=t,
            drag_n=drag_n,
            lift_n=lift_n,
            specific_force_x_mps2=fx,
            specific_force_z_mps2=fz,
            body_rate_y_radps=rate_y,
            riser_force_x_n=self._load_kg * fx * riser_scale,
            riser_force_z_n=self._load_kg * fz * riser_scale,
            static_pressure_pa=float(pressure_pa(float(h))),
            east_m=east,
            north_m=north,
            map_x_m=east,
            map_y_m=north,
            ground_velocity_x_mps=v + _dot(body[0], wind),
            ground_velocity_y_mps=_dot(body[1], wind),
            ground_velocity_z_mps=_dot(body[2], wind),
            latitude_deg=lat,
            longitude_deg=lon,
            altitude_m=h,
            body_rate_x_radps=rate_x,
            body_rate_z_radps=rate_z,
            heading_deg=math.degrees(psi) % 360.0,
            bank_deg=math.degrees(phi),
            ground_velocity_east_mps=ground[0],
            ground_velocity_north_mps=ground[1],
            ground_velocity_up_mps=ground[2],
            orientation_xyzw=orientation_xyzw(psi, theta, phi),
            left_brake=left,
            right_brake=right,
            magnetic_field_ut=in_body(body, self._field_enu_ut),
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
        rates = (truth.body_rate_x_radps, truth.body_rate_y_radps, truth.body_rate_z_radps)
        noise = self.noise(tick_index)
        if noise is None:
            return SensorReadings(
                (fx, 0.0, fz),
                rates,
                truth.static_pressure_pa,
                truth.latitude_deg,
                truth.longitude_deg,
                truth.altitude_m,
                truth.ground_velocity_enu_mps,
                truth.magnetic_field_ut,
            )
        a, g = noise.accel_mps2, noise.gyro_radps
        lat, lon = self.geodetic_deg(
            truth.east_m + noise.east_m, truth.north_m + noise.north_m, truth.altitude_m
        )
        return SensorReadings(
            (fx + a[0], a[1], fz + a[2]),
            (rates[0] + g[0], rates[1] + g[1], rates[2] + g[2]),
            truth.static_pressure_pa + noise.pressure_pa,
            lat,
            lon,
            truth.altitude_m + noise.up_m,
            _add(truth.ground_velocity_enu_mps, noise.velocity_mps),
            _add(truth.magnetic_field_ut, noise.magnetic_field_ut),
        )


def orientation_xyzw(heading_rad: float, path_angle_rad: float, bank_rad: float) -> tuple:
    """Quaternion ``(x, y, z, w)`` of ``parafoil`` in ``map`` (ENU).

    ``q = q_z(pi/2 - psi) q_y(theta) q_x(phi)``: yaw from east to the heading, then the path
    angle about the new y (positive turns x downwards), then the bank about x.
    """
    yaw = 0.5 * (0.5 * math.pi - heading_rad)
    pitch, roll = 0.5 * path_angle_rad, 0.5 * bank_rad
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    return (
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
        cz * cy * cx + sz * sy * sx,
    )


def body_axes(heading_rad: float, path_angle_rad: float, bank_rad: float) -> tuple:
    """The ``parafoil`` axes x, y, z as ENU unit vectors.

    x along the air velocity, z the lift's direction (the up-normal tilted right by the
    bank), y = z cross x (to the left); the rows of the rotation's transpose.
    """
    sin_t, cos_t = math.sin(path_angle_rad), math.cos(path_angle_rad)
    sin_p, cos_p = math.sin(heading_rad), math.cos(heading_rad)
    sin_f, cos_f = math.sin(bank_rad), math.cos(bank_rad)
    x = (cos_t * sin_p, cos_t * cos_p, -sin_t)
    up_normal = (sin_t * sin_p, sin_t * cos_p, cos_t)
    right = (cos_p, -sin_p, 0.0)
    z = tuple(cos_f * up_normal[i] + sin_f * right[i] for i in range(3))
    right_wing = tuple(-sin_f * up_normal[i] + cos_f * right[i] for i in range(3))
    y = tuple(-component for component in right_wing)
    return x, y, z


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _add(a, b) -> tuple[float, float, float]:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def magnetic_field_enu_ut(
    declination_deg: float, inclination_deg: float, field_ut: float
) -> tuple[float, float, float]:
    """The magnetic field vector in ENU from its declination, inclination and intensity, uT.

    North component ``F cos(I) cos(D)``, east ``F cos(I) sin(D)``, up ``-F sin(I)`` (a
    positive inclination points the field down, as in the northern hemisphere).
    """
    d, i = math.radians(declination_deg), math.radians(inclination_deg)
    horizontal = field_ut * math.cos(i)
    return (horizontal * math.sin(d), horizontal * math.cos(d), -field_ut * math.sin(i))


def in_body(axes: tuple, vector_enu: tuple) -> tuple[float, float, float]:
    """An ENU vector's components along the ``parafoil`` axes (:func:`body_axes`)."""
    return (_dot(axes[0], vector_enu), _dot(axes[1], vector_enu), _dot(axes[2], vector_enu))


@dataclass(frozen=True)
class LandingSummary:
    """Where and how a drop touched down (guided_descent.md, "End of a drop").

    ``vertical_speed_mps`` is dh/dt (negative down); ``heading_deg`` the canopy's heading
    (of the air velocity), clockwise from north; ``miss_m`` and ``miss_bearing_deg`` (from
    the target to the landing point, clockwise from north) are None without a target.
    """

    time_s: float
    east_m: float
    north_m: float
    latitude_deg: float
    longitude_deg: float
    ground_speed_mps: float
    vertical_speed_mps: float
    heading_deg: float
    miss_m: Optional[float] = None
    miss_bearing_deg: Optional[float] = None

    def as_dict(self) -> dict[str, float]:
        """The JSON keys (``miss_*`` only with a target)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        if self.miss_m is None:
            del values['miss_m'], values['miss_bearing_deg']
        return values

    def key_values(self) -> tuple[tuple[str, str], ...]:
        """The keys of :meth:`as_dict`, each value its exact ``repr`` (the ``landing`` topic)."""
        return tuple((key, repr(float(value))) for key, value in self.as_dict().items())

    @classmethod
    def from_key_values(cls, pairs: Iterable[tuple[str, str]]) -> 'LandingSummary':
        """The summary of :meth:`key_values` (keys of other fields are ignored).

        Raises
        ------
        ValueError
            A field other than ``miss_*`` is missing or a value is not a number.
        """
        values = dict(pairs)
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in values and not n.startswith('miss_')]
        if missing:
            raise ValueError(f'landing summary without {", ".join(missing)}')
        return cls(**{n: float(values[n]) for n in names if n in values})

    def text(self) -> str:
        """One line for a log."""
        line = (
            f'landed at t = {self.time_s:.2f} s, {self.east_m:.1f} m east, {self.north_m:.1f} m'
            f' north ({self.latitude_deg:.6f}, {self.longitude_deg:.6f}), ground speed'
            f' {self.ground_speed_mps:.2f} m/s, vertical speed {self.vertical_speed_mps:.2f}'
            f' m/s, heading {self.heading_deg:.1f} deg'
        )
        if self.miss_m is not None:
            line += f'; miss {self.miss_m:.1f} m, bearing {self.miss_bearing_deg:.1f} deg'
        return line


def landing_summary(
    telemetry: 'Telemetry', state: GuidedSample, target: Optional[tuple[float, float]] = None
) -> LandingSummary:
    """The landing summary of a drop whose last state is ``state`` (at touchdown)."""
    truth = telemetry.sample(state)
    miss = bearing = None
    if target is not None:
        t_east, t_north = telemetry.local_en_m(target[0], target[1], float(state.altitude_m))
        miss = math.hypot(truth.east_m - t_east, truth.north_m - t_north)
        bearing = math.degrees(math.atan2(truth.east_m - t_east, truth.north_m - t_north)) % 360
    return LandingSummary(
        time_s=truth.time_s,
        east_m=truth.east_m,
        north_m=truth.north_m,
        latitude_deg=truth.latitude_deg,
        longitude_deg=truth.longitude_deg,
        ground_speed_mps=math.hypot(
            truth.ground_velocity_east_mps, truth.ground_velocity_north_mps
        ),
        vertical_speed_mps=truth.ground_velocity_up_mps,
        heading_deg=truth.heading_deg,
        miss_m=miss,
        miss_bearing_deg=bearing,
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
    #: GNSS velocity over ground in ``map`` (east, north, up), m/s.
    velocity_enu_mps: tuple[float, float, float]
    #: Magnetometer reading in ``parafoil``, uT.
    magnetic_field_ut: tuple[float, float, float]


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


@dataclass(frozen=True)
class NoiseDraw:
    """The noise of one tick, already scaled: add it to the truth."""

    accel_mps2: tuple[float, float, float]
    gyro_radps: tuple[float, float, float]
    pressure_pa: float
    east_m: float
    north_m: float
    up_m: float
    velocity_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    magnetic_field_ut: tuple[float, float, float] = (0.0, 0.0, 0.0)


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
            velocity_mps=(n[10], n[11], n[12]),
            magnetic_field_ut=(n[13], n[14], n[15]),
        )
