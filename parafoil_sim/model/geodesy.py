"""A local east-north-up plane on the WGS 84 ellipsoid: geodetic positions near an origin.

The meridian and prime-vertical radii of curvature at the origin's latitude scale the
latitude and longitude offsets into metres north and east (a flat-Earth approximation good to
millimetres over the few kilometres of a drop; docs/telemetry.md compares it with the exact
geodetic-to-ECEF transformation). The telemetry places the load from the deploy point with
it, and the guidance places the load from its target.
"""

from dataclasses import dataclass
import math

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class LocalTangentPlane:
    """East-north offsets from an origin, m, and back; altitudes in m above the ellipsoid."""

    latitude_deg: float
    longitude_deg: float

    @property
    def radii_m(self) -> tuple[float, float]:
        """Meridian and prime-vertical radii of curvature at the origin, m."""
        w = 1.0 - WGS84_E2 * math.sin(math.radians(self.latitude_deg)) ** 2
        return WGS84_A_M * (1.0 - WGS84_E2) / w**1.5, WGS84_A_M / math.sqrt(w)

    def geodetic_deg(self, east_m: float, north_m: float, altitude_m: float):
        """Latitude and longitude, deg, of a point ``east_m``, ``north_m`` from the origin."""
        meridian, prime = self.radii_m
        cos_lat = math.cos(math.radians(self.latitude_deg))
        lat = self.latitude_deg + math.degrees(north_m / (meridian + altitude_m))
        lon = self.longitude_deg + math.degrees(east_m / ((prime + altitude_m) * cos_lat))
        return lat, lon

    def en_m(self, latitude_deg: float, longitude_deg: float, altitude_m: float):
        """East and north of a geodetic point from the origin, m (geodetic_deg inverted)."""
        meridian, prime = self.radii_m
        cos_lat = math.cos(math.radians(self.latitude_deg))
        north = math.radians(latitude_deg - self.latitude_deg) * (meridian + altitude_m)
        east = math.radians(longitude_deg - self.longitude_deg) * ((prime + altitude_m) * cos_lat)
        return east, north
