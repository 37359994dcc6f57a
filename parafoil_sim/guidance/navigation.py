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
estimated wind.
The stack is told the local field's declination and inclination (as a real one takes them
from a magnetic model); the reading's own magnitude sets the scale.
"""

from dataclasses import dataclass
import math
from typing import Optional

from ..model.atmosphere import pressure_altitude_m
from ..model.geodesy import LocalTangentPlane
from ..model.stepper import Phase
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


@dataclass(frozen=True)
class NavigationSettings:
    """What the stack knows beforehand: the target and the local magnetic field."""

    target_latitude_deg: float
    target_longitude_deg: float
    target_altitude_m: float = 0.0
    magnetic_declination_deg: float = 0.0
    magnetic_inclination_deg: float = 60.0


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
    course through the air that the GNSS velocity and the wind estimate give) is taken.
    """
    bx, by, bz = field_body
    magnitude = math.sqrt(bx * bx + by * by + bz * bz)
    cos_t, sin_t = math.cos(path_angle_rad), math.sin(path_angle_rad)
    k = (-magnitude * math.sin(inclination_rad) + sin_t * bx) / cos_t
    rho, alpha = math.hypot(by, bz), math.atan2(by, bz)
    spread = math.acos(min(max(k / rho, -1.0), 1.0)) if rho > 0.0 else 0.0
    candidates = []
    for bank in (wrap_rad(alpha + spread), wrap_rad(alpha - spread)):
        c, s = math.cos(bank), math.sin(bank)
        ly, lz = c * by - s * bz, s * by + c * bz
        lx = cos_t * bx + sin_t * lz
        heading = wrap_rad(math.atan2(ly, lx) + declination_rad) % (2.0 * math.pi)
        candidates.append((abs(wrap_rad(heading - heading_hint_rad)), heading, bank))
    _, heading, bank = min(candidates)
    return heading, bank


class NavigationFilter:
    """Sensor readings in, :class:`~.homing.Navigation` out (see the module's docstring)."""

    def __init__(self, settings: NavigationSettings):
        self.settings = settings
        self._plane = LocalTangentPlane(
            settings.target_latitude_deg, settings.target_longitude_deg
        )
        self._declination = math.radians(settings.magnetic_declination_deg)
        self._inclination = math.radians(settings.magnetic_inclination_deg)
        self._air: Optional[tuple[float, float, float]] = None

    def set_air_estimate(self, airspeed_mps: float, wind_east_mps: float, wind_north_mps: float):
        """The law's estimate of the horizontal airspeed and the wind, for the next ticks."""
        self._air = (airspeed_mps, wind_east_mps, wind_north_mps)

    def update(self, r: NavigationInputs) -> Navigation:
        """The navigation estimate at this tick."""
        airspeed, wind_e, wind_n = self._air or (
            math.hypot(r.velocity_east_mps, r.velocity_north_mps),
            0.0,
            0.0,
        )
        path_angle = math.atan2(-r.velocity_up_mps, max(airspeed, 1e-3))
        course = math.atan2(r.velocity_east_mps - wind_e, r.velocity_north_mps - wind_n)
        heading, _ = compass_heading_rad(
            r.magnetic_field_t, path_angle, self._inclination, self._declination, course
        )
        east, north = self._plane.en_m(r.latitude_deg, r.longitude_deg, r.altitude_m)
        height = pressure_altitude_m(r.static_pressure_pa) - self.settings.target_altitude_m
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
