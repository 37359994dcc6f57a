"""Where and how a drop touched down: the landing summary of guided_descent.md."""

from dataclasses import dataclass, fields
import math
from typing import Iterable, Optional

from ..model.guided import GuidedSample
from .telemetry import Telemetry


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
    telemetry: Telemetry, state: GuidedSample, target: Optional[tuple[float, float]] = None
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
