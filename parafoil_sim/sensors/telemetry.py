"""What the instruments on the load read: IMU, barometer, GNSS, magnetometer, riser load.

Pure (math and numpy, no rclpy): :class:`Telemetry` turns one state of a plant into one
:class:`TelemetrySample`, the instruments' truth, from the plant's truth kinematics
(:class:`~parafoil_sim.model.kinematics.Kinematics`: forces, specific force, body rate,
orientation, ground position and velocity); :meth:`Telemetry.readings` adds the tick's noise
(:mod:`.noise`). The node only copies their fields into messages and
``simulate_opening --csv`` writes them as columns. Frames as in
:mod:`parafoil_sim.model.kinematics`.

The instruments sit on the load: the point mass's one point, the rigid body's load W
(rigid_body.md, "End, sensors and outputs"); which plant flies is the kinematics' business,
not the sensors'. The odometry is the centre of mass's (the point mass's one point).

IMU
    The accelerometer reads the specific force at the load (``a_W - g``), the gyro the body
    rate (in ``parafoil``); three components each.

Riser load
    The force the risers put on the load, the plant's (:attr:`Kinematics.riser_force_n`):
    the load's mass times its specific force less its own aerodynamic force (the point
    mass: the load rides the system's acceleration, and its own drag is part of the
    system's, so m_w f), scaled by the snatch's tension at line stretch.

Barometer
    The static pressure of the 1976 atmosphere at the load's altitude.

GNSS
    Position: local east-north-up about the deploy point on the WGS 84 ellipsoid
    (:class:`~parafoil_sim.model.geodesy.LocalTangentPlane`: north / (M + h) and east /
    ((N + h) cos lat0) radians, M and N the meridian and prime-vertical radii at the deploy
    latitude); over a drop (a few km) good to well under a metre. Velocity: the velocity over
    ground in ``map``, the time derivative of the ground position, so of the fix.

Magnetometer
    The local field of the settings (:func:`.settings.magnetic_field_enu_ut`) read in the
    banked ``parafoil`` frame (the rows of the body axes dotted into it).
"""

import math
from typing import Callable, NamedTuple, Optional

from ..model.atmosphere import pressure_pa
from ..model.dynamics import snatch_tension_n, SnatchConstants
from ..model.geodesy import LocalTangentPlane
from ..model.guided import GuidedInputs
from ..model.kinematics import in_body, KinematicsSource, PointMassKinematics
from ..model.parameters import OpeningInputs
from .noise import NoiseDraw, NoiseSigmas, SensorNoise
from .settings import TelemetrySettings


class TelemetrySample(NamedTuple):
    """The instruments' truth at one state (no noise). Vectors are in ``parafoil``.

    The point mass's ``specific_force_*`` and ``riser_force_*`` have no y component (drag
    along -x, lift along z of the banked body); ``east_m``, ``north_m`` are the ground
    position from the deploy point (with wind drift), ``map_x_m``, ``map_y_m`` the same in
    ``map`` (ENU: the same numbers); ``ground_velocity_x/y/z`` is the velocity over ground
    (air velocity plus wind) in ``parafoil`` and ``ground_velocity_east/north/up`` the same
    in ``map`` (the GNSS velocity); ``orientation_xyzw`` is ``parafoil`` in ``map``. Position
    and velocity are the load's; the odometry's (the centre of mass) are
    ``odometry_position_m`` and ``odometry_velocity_mps``, the same numbers for the point
    mass. A named tuple, as :class:`~parafoil_sim.model.kinematics.Kinematics`: one is built
    per tick (a frozen dataclass of these 36 fields cost some 6 us to build, at 1000 Hz).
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
    #: The y components of the specific force and the riser force (the rigid body's
    #: sideslip and swing; zero for the point mass).
    specific_force_y_mps2: float = 0.0
    riser_force_y_n: float = 0.0
    #: The odometry: the centre of mass's position in ``map`` (x east, y north, z altitude)
    #: and velocity over ground in ``parafoil`` (the point mass's: its one point's).
    odometry_position_m: tuple = (0.0, 0.0, 0.0)
    odometry_velocity_mps: tuple = (0.0, 0.0, 0.0)
    #: Angle of attack and sideslip at the canopy, deg (the rigid body's; None for the
    #: point mass).
    angle_of_attack_deg: Optional[float] = None
    sideslip_deg: Optional[float] = None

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
        """|f|, m/s^2 (the point mass's: sqrt(D^2 + L^2) / M)."""
        return math.hypot(
            self.specific_force_x_mps2, self.specific_force_y_mps2, self.specific_force_z_mps2
        )

    @property
    def riser_force_n(self) -> float:
        """|riser force|, N (the point mass's: m_w |f|)."""
        return math.hypot(self.riser_force_x_n, self.riser_force_y_n, self.riser_force_z_n)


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


class SensorReadings(NamedTuple):
    """What the imu, barometer and GNSS report at one tick (noisy when sensor_noise is on).

    A named tuple, as :class:`TelemetrySample`: one is built per tick.
    """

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


class Telemetry:
    """Turn states of one drop into telemetry samples, and draw its sensor noise.

    Parameters
    ----------
    inputs
        The model inputs of the drop.
    settings
        Deploy point, heading, wind and noise.
    guided
        The heading and air the drop flies in; default the settings'
        (:meth:`TelemetrySettings.guided_inputs`).
    kinematics
        The plant's truth (the flight loop passes its plant's, so the drop's constants are
        computed once); default the point mass of ``inputs`` and ``guided``.
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        settings: Optional[TelemetrySettings] = None,
        guided: Optional[GuidedInputs] = None,
        kinematics: Optional[KinematicsSource] = None,
    ):
        self.inputs = inputs
        self.settings = settings or TelemetrySettings()
        s = self.settings
        if kinematics is None:
            kinematics = PointMassKinematics(inputs, guided or s.guided_inputs())
        self.kinematics = kinematics
        self._load_kg = inputs.load_mass_kg
        self._snatch = SnatchConstants.from_inputs(inputs)
        self._plane = LocalTangentPlane(s.deploy_latitude_deg, s.deploy_longitude_deg)
        self._noise = SensorNoise(s.noise_seed, self.sigmas()) if s.sensor_noise else None
        self._field_enu_ut = s.magnetic_field_enu_ut()

    def sigmas(self) -> NoiseSigmas:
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

    @property
    def sensor_noise(self) -> Optional[SensorNoise]:
        """The drop's noise generator (None when sensor_noise is off)."""
        return self._noise

    @property
    def plane(self) -> LocalTangentPlane:
        """The local plane about the deploy point that places the fix."""
        return self._plane

    @property
    def field_enu_ut(self) -> tuple[float, float, float]:
        """The local field the magnetometer reads, in ``map``, uT."""
        return self._field_enu_ut

    def sample(self, state) -> TelemetrySample:
        """The telemetry truth at one state of the plant (a guided or vertical-plane sample)."""
        k = self.kinematics.at(state)
        fx, fy, fz = k.specific_force_mps2
        rx, ry, rz = k.riser_force_n
        alpha, beta = k.angle_of_attack_rad, k.sideslip_rad
        east, north, h = k.east_m, k.north_m, k.altitude_m
        lat, lon = self.geodetic_deg(east, north, h)
        # the snatch's tension adds along the risers (1 exactly without one, or after it)
        riser_scale = 1.0
        tension_n = snatch_tension_n(k.time_s, self._snatch)
        if tension_n > 0.0:
            riser_scale += tension_n / (self._load_kg * math.hypot(fx, fz))
        return TelemetrySample(
            time_s=k.time_s,
            drag_n=k.drag_n,
            lift_n=k.lift_n,
            specific_force_x_mps2=fx,
            specific_force_z_mps2=fz,
            body_rate_y_radps=k.body_rate_radps[1],
            riser_force_x_n=rx * riser_scale,
            riser_force_z_n=rz * riser_scale,
            static_pressure_pa=float(pressure_pa(float(h))),
            east_m=east,
            north_m=north,
            map_x_m=east,
            map_y_m=north,
            ground_velocity_x_mps=k.ground_velocity_mps[0],
            ground_velocity_y_mps=k.ground_velocity_mps[1],
            ground_velocity_z_mps=k.ground_velocity_mps[2],
            latitude_deg=lat,
            longitude_deg=lon,
            altitude_m=h,
            body_rate_x_radps=k.body_rate_radps[0],
            body_rate_z_radps=k.body_rate_radps[2],
            heading_deg=k.heading_deg,
            bank_deg=k.bank_deg,
            ground_velocity_east_mps=k.ground_velocity_enu_mps[0],
            ground_velocity_north_mps=k.ground_velocity_enu_mps[1],
            ground_velocity_up_mps=k.ground_velocity_enu_mps[2],
            orientation_xyzw=k.orientation_xyzw,
            left_brake=k.left_brake,
            right_brake=k.right_brake,
            magnetic_field_ut=in_body(k.body_axes, self._field_enu_ut),
            specific_force_y_mps2=fy,
            riser_force_y_n=ry * riser_scale,
            odometry_position_m=k.centre_enu_m,
            odometry_velocity_mps=k.centre_ground_velocity_mps,
            angle_of_attack_deg=None if alpha is None else math.degrees(alpha),
            sideslip_deg=None if beta is None else math.degrees(beta),
        )

    def geodetic_deg(self, east_m: float, north_m: float, altitude_m: float):
        """Latitude and longitude, deg, of a local east-north-up offset from the deploy point."""
        return self._plane.geodetic_deg(east_m, north_m, altitude_m)

    def local_en_m(self, latitude_deg: float, longitude_deg: float, altitude_m: float):
        """East and north of a geodetic point from the deploy point, m (geodetic_deg inverted)."""
        return self._plane.en_m(latitude_deg, longitude_deg, altitude_m)

    def noise(self, tick_index: int) -> Optional[NoiseDraw]:
        """The noise of tick ``tick_index`` (None when sensor_noise is off)."""
        return None if self._noise is None else self._noise.draw(tick_index)

    def readings(self, truth: TelemetrySample, tick_index: int) -> SensorReadings:
        """What the sensors report at tick ``tick_index``: the truth, plus noise when on."""
        fx, fy = truth.specific_force_x_mps2, truth.specific_force_y_mps2
        fz = truth.specific_force_z_mps2
        rates = (truth.body_rate_x_radps, truth.body_rate_y_radps, truth.body_rate_z_radps)
        noise = self.noise(tick_index)
        if noise is None:
            return SensorReadings(
                (fx, fy, fz),
                rates,
                truth.static_pressure_pa,
                truth.latitude_deg,
                truth.longitude_deg,
                truth.altitude_m,
                truth.ground_velocity_enu_mps,
                truth.magnetic_field_ut,
            )
        a, g = noise.accel_mps2, noise.gyro_radps
        lat, lon, altitude, pressure, velocity, field = navigation_readings(
            self.geodetic_deg,
            truth.east_m,
            truth.north_m,
            truth.altitude_m,
            truth.static_pressure_pa,
            truth.ground_velocity_enu_mps,
            truth.magnetic_field_ut,
            noise,
        )
        return SensorReadings(
            (fx + a[0], fy + a[1], fz + a[2]),
            (rates[0] + g[0], rates[1] + g[1], rates[2] + g[2]),
            pressure,
            lat,
            lon,
            altitude,
            velocity,
            field,
        )


def navigation_readings(
    geodetic_deg: Callable,
    east_m,
    north_m,
    altitude_m,
    static_pressure_pa,
    velocity_enu_mps: tuple,
    magnetic_field_ut: tuple,
    noise: NoiseDraw,
) -> tuple:
    """What the GNSS, barometer and magnetometer report: the truth plus the tick's noise.

    ``(latitude, longitude, altitude, static pressure, velocity ENU, field)``: the fix is the
    truth's east and north plus their noise placed by ``geodetic_deg`` (the telemetry's
    local plane), the others the truth plus their noise. Floats for one drop
    (:meth:`Telemetry.readings`), or arrays of many drops and their draws
    (:meth:`.noise.NoiseDraw.of`): the lockstep loop's.
    """
    lat, lon = geodetic_deg(east_m + noise.east_m, north_m + noise.north_m, altitude_m)
    return (
        lat,
        lon,
        altitude_m + noise.up_m,
        static_pressure_pa + noise.pressure_pa,
        _add(velocity_enu_mps, noise.velocity_mps),
        _add(magnetic_field_ut, noise.magnetic_field_ut),
    )


def _add(a, b) -> tuple[float, float, float]:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])
