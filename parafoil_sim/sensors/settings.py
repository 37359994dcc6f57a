"""The settings of a drop's sensors and position: deploy point, heading, wind, noise, target.

:class:`TelemetrySettings` is checked like the model inputs (each number by its
:class:`~parafoil_sim.model.parameters.InputSpec`); it is also where the heading and the
constant wind of a drop come from, so :meth:`TelemetrySettings.guided_inputs` is the one
place the guided descent's inputs are built from them (node, offline tools, studies).

Magnetometer field
    A constant local field (no crustal anomaly, no change over the drop): declination D
    (clockwise from true north, east positive), inclination I (below the horizon, positive
    in the northern hemisphere) and total intensity F give, in ENU,
    ``(F cos(I) sin(D), F cos(I) cos(D), -F sin(I))`` (:func:`magnetic_field_enu_ut`). The
    defaults are the field at PX4 SITL's home (the default deploy point).
"""

from dataclasses import dataclass, fields
import math
from typing import Any, Mapping, Optional

from ..model.guided import GuidedInputs, WindProfile
from ..model.input_specs import WIND_SPECS
from ..model.parameters import InputError, InputSpec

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
    *WIND_SPECS,  # the one bound of the wind, beside the model's inputs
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

    def guided_inputs(self, wind_profile: Optional[WindProfile] = None) -> GuidedInputs:
        """The guided descent's heading and air: these settings' heading and constant wind.

        ``wind_profile`` (a node parameter, a CSV file offline) replaces the constant wind
        where it has rows. The one builder of :class:`GuidedInputs` from the settings.
        """
        return GuidedInputs(
            track_heading_deg=self.track_heading_deg,
            wind_east_mps=self.wind_east_mps,
            wind_north_mps=self.wind_north_mps,
            wind_profile=WindProfile() if wind_profile is None else wind_profile,
        )

    def magnetic_field_enu_ut(self) -> tuple[float, float, float]:
        """The local magnetic field in ``map`` (ENU), uT (:func:`magnetic_field_enu_ut`)."""
        return magnetic_field_enu_ut(
            self.magnetic_declination_deg, self.magnetic_inclination_deg, self.magnetic_field_ut
        )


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
