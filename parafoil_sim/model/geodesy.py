"""A local east-north-up plane on the WGS 84 ellipsoid: geodetic positions near an origin.

The meridian and prime-vertical radii of curvature at the origin's latitude scale the
latitude and longitude offsets into metres north and east (a flat-Earth approximation good to
millimetres over the few kilometres of a drop; docs/telemetry.md compares it with the exact
geodetic-to-ECEF transformation). The telemetry places the load from the deploy point with
it (:mod:`parafoil_sim.sensors.telemetry`), and the guidance places the load from its
target.
"""

from dataclasses import dataclass
import math

#: WGS 84 semi-major axis, m, and first eccentricity squared: the package's only Earth radii
#: (test_architecture.py fails on another module that defines or computes one).
WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class LocalTangentPlane:
    """East-north offsets from an origin, m, and back; altitudes in m above the ellipsoid."""

    latitude_deg: float
    longitude_deg: float

    def __post_init__(self) -> None:
        w = 1.0 - WGS84_E2 * math.sin(math.radians(self.latitude_deg)) ** 2
        object.__setattr__(self, '_meridian_m', WGS84_A_M * (1.0 - WGS84_E2) / w**1.5)
        object.__setattr__(self, '_prime_m', WGS84_A_M / math.sqrt(w))
        object.__setattr__(self, '_cos_lat', math.cos(math.radians(self.latitude_deg)))
        constants = (self.latitude_deg, self.longitude_deg, self._meridian_m, self._prime_m)
        object.__setattr__(self, '_constants', (*constants, self._cos_lat))

    @property
    def radii_m(self) -> tuple[float, float]:
        """Meridian and prime-vertical radii of curvature at the origin, m."""
        return self._meridian_m, self._prime_m

    @property
    def constants(self) -> tuple[float, float, float, float, float]:
        """What :func:`geodetic_deg` and :func:`plane_en_m` take: origin, radii, cos(latitude)."""
        return self._constants

    def geodetic_deg(self, east_m: float, north_m: float, altitude_m: float):
        """Latitude and longitude, deg, of a point ``east_m``, ``north_m`` from the origin."""
        return geodetic_deg(*self._constants, east_m, north_m, altitude_m)

    def en_m(self, latitude_deg: float, longitude_deg: float, altitude_m: float):
        """East and north of a geodetic point from the origin, m (geodetic_deg inverted)."""
        return plane_en_m(*self._constants, latitude_deg, longitude_deg, altitude_m)


def plane_en_m(
    origin_latitude_deg: float, origin_longitude_deg: float, meridian_m: float, prime_m: float,
    cos_latitude: float, latitude_deg: float, longitude_deg: float, altitude_m: float,
) -> tuple[float, float]:  # fmt: skip
    """:meth:`LocalTangentPlane.en_m` on floats (:attr:`~LocalTangentPlane.constants`).

    A function of floats only, so that the guidance's batch can compile it (numba).
    """
    north = math.radians(latitude_deg - origin_latitude_deg) * (meridian_m + altitude_m)
    east = math.radians(longitude_deg - origin_longitude_deg) * (
        (prime_m + altitude_m) * cos_latitude
    )
    return east, north


#: Degrees per radian: x * DEG_PER_RAD is math.degrees(x) to the bit, and takes arrays too.
DEG_PER_RAD = 180.0 / math.pi


def geodetic_deg(latitude_deg, longitude_deg, meridian_m, prime_m, cos_lat, east_m, north_m,
                 altitude_m):  # fmt: skip
    """Latitude and longitude, deg, of ``east_m``, ``north_m`` from an origin (floats or arrays).

    The origin's ``latitude_deg``, ``longitude_deg``, its radii of curvature and the cosine
    of its latitude (:attr:`LocalTangentPlane.constants`): so that many planes (one a drop)
    take one call of arrays.
    """
    lat = latitude_deg + DEG_PER_RAD * (north_m / (meridian_m + altitude_m))
    lon = longitude_deg + DEG_PER_RAD * (east_m / ((prime_m + altitude_m) * cos_lat))
    return lat, lon
