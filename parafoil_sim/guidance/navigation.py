"""From what the sensors of the load report to what the guidance law needs.

A real stack has no truth: it reads the GNSS fix and velocity, the magnetometer and the
barometer. :class:`NavigationFilter` turns one set of readings (:class:`NavigationInputs`) into
a :class:`~.homing.Navigation`: position east and north of the target (from the fix, on a
local plane at the target), height above the target (barometric, from the static pressure
and the target's elevation), the ground velocity (the GNSS velocity as it is) and the compass
heading.

**Compass.** The magnetometer reads the local field in the body frame ``parafoil`` (x along
the air velocity, y left, z up), which is the map (east-north-up) turned by the heading psi,
the path angle theta (nose down) and the bank phi (right wing down). With theta known, the
reading gives both phi and psi (:func:`compass_heading_rad`): levelled, the field must dip
below the horizon by the inclination, which fixes phi; its horizontal direction is then the
magnetic north. The filter takes theta from the GNSS sink over the estimated horizontal
airspeed, ``atan2(-v_up, V)`` (the air path's angle when the air does not move vertically),
and picks between the two roots with the course through the air, the GNSS velocity less the
estimated wind. The body's x axis is along the air velocity on the point mass; a canopy that
flies at an angle of attack (the rigid body, docs/rigid_body.md) has its nose that much above
the air path, and the stack is told its trim angle of attack
(:attr:`NavigationSettings.trim_angle_of_attack_deg`, 0 for the point mass): the pitch it
levels by is the path angle less it. Levelled by the path angle, the rigid body's field
(its nose some 17 deg higher than the path) had no root for most headings and the compass
read one fixed heading.
The stack is told the local field's declination and inclination (as a real one takes them
from a magnetic model); the reading's own magnitude sets the scale.
"""

from dataclasses import dataclass
import enum
import math
from typing import Optional

from ..model.atmosphere import pressure_altitude_m, pressure_pa
from ..model.geodesy import LocalTangentPlane, plane_en_m
from ..model.input_specs import InputSpec
from ..model.stepper import Phase
from ..sensors.settings import TELEMETRY_SPECS_BY_NAME
from .homing import Navigation, wrap_rad

#: The phase in which the canopy can be steered.
GLIDING = Phase.GLIDING.value


@dataclass(frozen=True)
class NavigationInputs:
    """What the filter reads at one control tick: the sensor topics (SI units) and the phase."""

    time_s: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    velocity_east_mps: float
    velocity_north_mps: float
    velocity_up_mps: float
    magnetic_field_t: tuple[float, float, float]
    static_pressure_pa: float
    phase: str


#: The canopy's trim angle of attack the stack is told (NavigationSettings and the
#: ``homing_guidance`` node's parameter): its compass levels the field by the path angle less
#: it. 0 for the point mass; a rigid body's is its steady glide's
#: (``simulate_opening --descent-model rigid_body --json``: ``final_angle_of_attack_deg``).
TRIM_ANGLE_OF_ATTACK_SPEC = InputSpec(
    'trim_angle_of_attack_deg',
    0.0,
    -45.0,
    45.0,
    'deg',
    "the canopy's trim angle of attack, nose up (0 for the point mass)",
)


@dataclass(frozen=True)
class NavigationSettings:
    """What the stack knows beforehand: the target and the local magnetic field."""

    target_latitude_deg: float
    target_longitude_deg: float
    target_altitude_m: float = 0.0
    magnetic_declination_deg: float = 0.0
    magnetic_inclination_deg: float = 60.0
    #: Angle between the body's x axis and the velocity through the air in the steady glide,
    #: deg, positive nose up (the canopy's rigging and trim): 0 on the point mass, whose body
    #: axis is the air velocity; the rigid body's from :func:`.model.rigid_trim.rigid_trim`.
    trim_angle_of_attack_deg: float = TRIM_ANGLE_OF_ATTACK_SPEC.default


def compass_heading_rad(
    field_body: tuple[float, float, float], path_angle_rad: float, inclination_rad: float,
    declination_rad: float, heading_hint_rad: float,
) -> tuple[float, float]:  # fmt: skip
    """Heading (rad clockwise from true north, in [0, 2 pi)) and bank (rad) of a reading.

    With the path angle known, the reading fixes both up to a pair: levelled, the field must
    point below the horizon by the inclination. Undoing the bank phi (about x) and the path
    angle theta (about y), its vertical component is ``-sin(theta) B_x + cos(theta) (sin(phi)
    B_y + cos(phi) B_z) = -|B| sin(I)``, which phi solves twice; each root's levelled field
    gives a heading, ``atan2(B_y, B_x) + D``, and the one nearer ``heading_hint_rad`` (the
    course through the air that the GNSS velocity and the wind estimate give) is taken (on a
    tie the smaller heading, then the smaller bank).
    """
    bx, by, bz = field_body
    magnitude = math.sqrt(bx * bx + by * by + bz * bz)
    cos_t, sin_t = math.cos(path_angle_rad), math.sin(path_angle_rad)
    k = (-magnitude * math.sin(inclination_rad) + sin_t * bx) / cos_t
    rho, alpha = math.hypot(by, bz), math.atan2(by, bz)
    spread = math.acos(min(max(k / rho, -1.0), 1.0)) if rho > 0.0 else 0.0
    bank = wrap_rad(alpha + spread)
    heading = levelled_heading_rad(bx, by, bz, bank, cos_t, sin_t, declination_rad)
    error = abs(wrap_rad(heading - heading_hint_rad))
    other_bank = wrap_rad(alpha - spread)
    other = levelled_heading_rad(bx, by, bz, other_bank, cos_t, sin_t, declination_rad)
    other_error = abs(wrap_rad(other - heading_hint_rad))
    if other_error < error or (
        other_error == error and (other < heading or (other == heading and other_bank < bank))
    ):
        return other, other_bank
    return heading, bank


def levelled_heading_rad(bx, by, bz, bank_rad, cos_path, sin_path, declination_rad):
    """The heading, in [0, 2 pi), of field ``(bx, by, bz)`` levelled by a bank and a path angle."""
    c, s = math.cos(bank_rad), math.sin(bank_rad)
    ly, lz = c * by - s * bz, s * by + c * bz
    lx = cos_path * bx + sin_path * lz
    return wrap_rad(math.atan2(ly, lx) + declination_rad) % (2.0 * math.pi)


# The filter's tick on floats (as the law's, homing.py): the settings as a vector, the air
# estimate the law hands it as a state vector, each laid out by a tuple of names.

#: What the filter is told, as :func:`navigation_tick` reads it (:func:`navigation_config`):
#: the target's plane (:meth:`~parafoil_sim.model.geodesy.LocalTangentPlane.constants`),
#: the field, the trim angle of attack and the target's elevation.
NAVIGATION_CONFIG = ('target_latitude_deg', 'target_longitude_deg', 'meridian_m', 'prime_m',
                     'cos_latitude', 'declination_rad', 'inclination_rad', 'trim_aoa_rad',
                     'target_altitude_m')  # fmt: skip
(N_LATITUDE, N_LONGITUDE, N_MERIDIAN, N_PRIME, N_COS_LATITUDE, N_DECLINATION, N_INCLINATION,
 N_TRIM_AOA, N_TARGET_ALTITUDE) = range(len(NAVIGATION_CONFIG))  # fmt: skip
#: The air estimate (:meth:`NavigationFilter.set_air_estimate`; ``has_air`` 1 once given).
AIR_STATE = ('has_air', 'airspeed_mps', 'wind_east_mps', 'wind_north_mps')
A_HAS_AIR, A_AIRSPEED, A_WIND_EAST, A_WIND_NORTH = range(len(AIR_STATE))

#: The functions a batch compiles (numba), callees first.
COMPILED = ('levelled_heading_rad', 'compass_heading_rad', 'set_air', 'navigation_tick')


def navigation_config(settings: NavigationSettings) -> tuple[float, ...]:
    """The settings as :func:`navigation_tick` reads them (:data:`NAVIGATION_CONFIG`)."""
    plane = LocalTangentPlane(settings.target_latitude_deg, settings.target_longitude_deg)
    return (
        *plane.constants,
        math.radians(settings.magnetic_declination_deg),
        math.radians(settings.magnetic_inclination_deg),
        math.radians(settings.trim_angle_of_attack_deg),
        float(settings.target_altitude_m),
    )


def set_air(air, airspeed_mps, wind_east_mps, wind_north_mps) -> None:
    """Keep an air estimate in ``air`` (:data:`AIR_STATE`) for the next ticks."""
    air[A_HAS_AIR] = 1.0
    air[A_AIRSPEED], air[A_WIND_EAST], air[A_WIND_NORTH] = (
        airspeed_mps, wind_east_mps, wind_north_mps
    )  # fmt: skip


def navigation_tick(air, config, latitude_deg, longitude_deg, altitude_m, velocity_east_mps,
                    velocity_north_mps, velocity_up_mps, field_t, static_pressure_pa):  # fmt: skip
    """The filter at one tick (the module's docstring): ``(east, north, height, heading)``.

    ``air`` is :data:`AIR_STATE`, ``config`` :func:`navigation_config`'s, the rest
    :class:`NavigationInputs`' fields (``field_t`` the magnetometer's three).
    """
    ve, vn, vu = velocity_east_mps, velocity_north_mps, velocity_up_mps
    if air[A_HAS_AIR] != 0.0:
        airspeed, wind_e, wind_n = air[A_AIRSPEED], air[A_WIND_EAST], air[A_WIND_NORTH]
    else:
        airspeed, wind_e, wind_n = math.hypot(ve, vn), 0.0, 0.0
    path_angle = math.atan2(-vu, max(airspeed, 1e-3))
    course = math.atan2(ve - wind_e, vn - wind_n)
    heading, _ = compass_heading_rad(
        field_t,
        path_angle - config[N_TRIM_AOA],  # the nose's angle below the horizon
        config[N_INCLINATION],
        config[N_DECLINATION],
        course,
    )
    east, north = plane_en_m(
        config[N_LATITUDE], config[N_LONGITUDE], config[N_MERIDIAN], config[N_PRIME],
        config[N_COS_LATITUDE], latitude_deg, longitude_deg, altitude_m,
    )  # fmt: skip
    height = pressure_altitude_m(static_pressure_pa) - config[N_TARGET_ALTITUDE]
    return east, north, height, heading


class NavigationFilter:
    """Sensor readings in, :class:`~.homing.Navigation` out (see the module's docstring).

    :func:`navigation_tick` on this filter's :attr:`config` and :attr:`air`.
    """

    def __init__(self, settings: NavigationSettings):
        self.settings = settings
        self.config = navigation_config(settings)
        #: :data:`AIR_STATE`: the law's last estimate, or none yet.
        self.air = [0.0] * len(AIR_STATE)

    def set_air_estimate(self, airspeed_mps: float, wind_east_mps: float, wind_north_mps: float):
        """The law's estimate of the horizontal airspeed and the wind, for the next ticks."""
        set_air(self.air, airspeed_mps, wind_east_mps, wind_north_mps)

    def update(self, r: NavigationInputs) -> Navigation:
        """The navigation estimate at this tick."""
        east, north, height, heading = navigation_tick(
            self.air, self.config, r.latitude_deg, r.longitude_deg, r.altitude_m,
            r.velocity_east_mps, r.velocity_north_mps, r.velocity_up_mps, r.magnetic_field_t,
            r.static_pressure_pa,
        )  # fmt: skip
        return Navigation(
            time_s=r.time_s,
            east_m=east,
            north_m=north,
            height_m=height,
            velocity_east_mps=r.velocity_east_mps,
            velocity_north_mps=r.velocity_north_mps,
            velocity_up_mps=r.velocity_up_mps,
            heading_rad=heading,
            gliding=r.phase == GLIDING,
        )


# --- What a sample must be to be believed (issue 28) -------------------------------------
# A stack must not steer on a sample no instrument can read: a pressure of 0 Pa (the
# barometric height divides by it), NaN (the wind estimate keeps it in its running sums for
# the rest of the drop), a velocity of 1e308, a fix the receiver itself marks as no fix.
# :class:`SensorGate` keeps the last sample of each sensor that passes these checks and counts
# the others by :class:`SampleRefusal`; the navigation then reads only believed samples.

#: Altitudes a barometer or GNSS receiver on a load can report, m: from below the lowest
#: target elevation (-500 m) to above the highest deploy altitude the model takes (20 km).
ALTITUDE_RANGE_M = (-1000.0, 30000.0)
#: The static pressures of :data:`ALTITUDE_RANGE_M` in the standard atmosphere, Pa (the
#: pressure the lowest altitude reads is the upper end).
PRESSURE_RANGE_PA = (
    float(pressure_pa(ALTITUDE_RANGE_M[1])),
    float(pressure_pa(ALTITUDE_RANGE_M[0])),
)
#: Fastest speed over ground a GNSS velocity may report, m/s: above the fastest line stretch
#: the model takes (300 m/s) with any wind a drop flies in.
MAX_SPEED_MPS = 400.0
#: Magnitudes of the magnetic field a magnetometer may read, T: the Earth's main field (20 to
#: 70 uT, the bounds of the simulator's ``magnetic_field_ut``) within a factor of 2 either way,
#: for noise, calibration and the field of the load itself.
FIELD_RANGE_T = (
    0.5e-6 * TELEMETRY_SPECS_BY_NAME['magnetic_field_ut'].lower,
    2e-6 * TELEMETRY_SPECS_BY_NAME['magnetic_field_ut'].upper,
)
#: ``sensor_msgs/NavSatStatus`` status of a receiver without a fix.
STATUS_NO_FIX = -1


class SampleRefusal(enum.Enum):
    """Why a sensor sample is not believed; the value names it in the warning."""

    NO_FIX = 'fix without a fix'
    FIX = 'fix not finite or out of range'
    VELOCITY = 'fix_velocity not finite or too fast'
    FIELD = 'mag not finite or of no Earth-like magnitude'
    PRESSURE = 'static_pressure not finite or out of range'


def _finite(*values: float) -> bool:
    try:
        return all(math.isfinite(v) for v in values)
    except TypeError:  # not a number at all
        return False


def fix_refusal(
    time_s: float, status: int, latitude_deg: float, longitude_deg: float, altitude_m: float
) -> Optional[SampleRefusal]:
    """Why a GNSS fix is not believed, or None."""
    if status == STATUS_NO_FIX:
        return SampleRefusal.NO_FIX
    if not _finite(time_s, latitude_deg, longitude_deg, altitude_m):
        return SampleRefusal.FIX
    low, high = ALTITUDE_RANGE_M
    if abs(latitude_deg) > 90.0 or abs(longitude_deg) > 180.0 or not low <= altitude_m <= high:
        return SampleRefusal.FIX
    return None


def velocity_refusal(east_mps: float, north_mps: float, up_mps: float) -> Optional[SampleRefusal]:
    """Why a GNSS velocity (ENU) is not believed, or None."""
    if not _finite(east_mps, north_mps, up_mps):
        return SampleRefusal.VELOCITY
    if math.sqrt(east_mps * east_mps + north_mps * north_mps + up_mps * up_mps) > MAX_SPEED_MPS:
        return SampleRefusal.VELOCITY
    return None


def field_refusal(x_t: float, y_t: float, z_t: float) -> Optional[SampleRefusal]:
    """Why a magnetometer reading (T, body frame) is not believed, or None."""
    if not _finite(x_t, y_t, z_t):
        return SampleRefusal.FIELD
    magnitude = math.hypot(x_t, y_t, z_t)
    if not FIELD_RANGE_T[0] <= magnitude <= FIELD_RANGE_T[1]:
        return SampleRefusal.FIELD
    return None


def pressure_refusal(pressure_pa_: float) -> Optional[SampleRefusal]:
    """Why a static pressure (Pa) is not believed, or None."""
    low, high = PRESSURE_RANGE_PA
    if not _finite(pressure_pa_) or not low <= pressure_pa_ <= high:
        return SampleRefusal.PRESSURE
    return None


class SensorGate:
    """The last believed sample of each sensor, and the counts of the samples not believed.

    Each ``offer_*`` checks one sample (a few comparisons; nothing is formatted or logged) and
    keeps it or counts it; :meth:`readings` builds the control tick's
    :class:`NavigationInputs` from the samples kept, so a bad sample is never steered on and the
    last good one of that sensor holds until the next. :meth:`take_warning` gives one line with
    the counts since its last call (the node calls it once a second).
    """

    def __init__(self) -> None:
        self._fix: Optional[tuple[float, float, float, float]] = None
        self._velocity: Optional[tuple[float, float, float]] = None
        self._field: Optional[tuple[float, float, float]] = None
        self._pressure: Optional[float] = None
        #: Samples not believed, by reason, since the start.
        self.ignored_by = dict.fromkeys(SampleRefusal, 0)
        self._warned_by = dict.fromkeys(SampleRefusal, 0)

    def _count(self, refusal: SampleRefusal) -> bool:
        self.ignored_by[refusal] += 1
        return False

    def offer_fix(
        self, time_s: float, status: int, latitude_deg: float, longitude_deg: float,
        altitude_m: float,
    ) -> bool:  # fmt: skip
        """Keep a GNSS fix (True) or count it (False)."""
        refusal = fix_refusal(time_s, status, latitude_deg, longitude_deg, altitude_m)
        if refusal is not None:
            return self._count(refusal)
        self._fix = (float(time_s), float(latitude_deg), float(longitude_deg), float(altitude_m))
        return True

    def offer_velocity(self, east_mps: float, north_mps: float, up_mps: float) -> bool:
        """Keep a GNSS velocity, ENU (True), or count it (False)."""
        refusal = velocity_refusal(east_mps, north_mps, up_mps)
        if refusal is not None:
            return self._count(refusal)
        self._velocity = (float(east_mps), float(north_mps), float(up_mps))
        return True

    def offer_field(self, x_t: float, y_t: float, z_t: float) -> bool:
        """Keep a magnetometer reading, T (True), or count it (False)."""
        refusal = field_refusal(x_t, y_t, z_t)
        if refusal is not None:
            return self._count(refusal)
        self._field = (float(x_t), float(y_t), float(z_t))
        return True

    def offer_pressure(self, pressure_pa_: float) -> bool:
        """Keep a static pressure, Pa (True), or count it (False)."""
        refusal = pressure_refusal(pressure_pa_)
        if refusal is not None:
            return self._count(refusal)
        self._pressure = float(pressure_pa_)
        return True

    def readings(self, phase: str) -> Optional[NavigationInputs]:
        """The readings of the samples kept, or None until each sensor has given one."""
        fix, velocity, field, pressure = self._fix, self._velocity, self._field, self._pressure
        if fix is None or velocity is None or field is None or pressure is None:
            return None
        return NavigationInputs(
            time_s=fix[0],
            latitude_deg=fix[1],
            longitude_deg=fix[2],
            altitude_m=fix[3],
            velocity_east_mps=velocity[0],
            velocity_north_mps=velocity[1],
            velocity_up_mps=velocity[2],
            magnetic_field_t=field,
            static_pressure_pa=pressure,
            phase=phase,
        )

    @property
    def ignored(self) -> int:
        """Samples not believed, all reasons, since the start."""
        return sum(self.ignored_by.values())

    def take_warning(self) -> Optional[str]:
        """One line for the samples not believed since the last call, or None if none were."""
        new = {r: self.ignored_by[r] - self._warned_by[r] for r in SampleRefusal}
        if not any(new.values()):
            return None
        self._warned_by = dict(self.ignored_by)
        counts = ', '.join(f'{n} {r.value}' for r, n in new.items() if n)
        return (
            f'ignored: {sum(new.values())} sensor samples since the last warning ({counts});'
            f' {self.ignored} so far; steering on the last good sample of each'
        )
