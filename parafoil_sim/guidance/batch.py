"""Many flights' controllers at once: the interface the lockstep closed loop drives.

A controller flies one drop at a time (:class:`.controller.Controller`: ``update(readings)``
once a control tick). A study flies thousands of drops whose ticks fall at the same
simulated times (every draw starts at line stretch and ticks at the same rate), so it can
step them in lockstep and hand a controller the readings of all flights still in the air at
once. A controller class offers that by a class method ``batch``::

    class MyController:
        def __init__(self, settings: NavigationSettings): ...
        def update(self, readings: NavigationInputs) -> BrakeCommand: ...

        @classmethod
        def batch(cls, settings: Sequence[NavigationSettings]) -> BatchController: ...

``batch`` builds one object for flights ``0 .. len(settings) - 1`` (flight k told
``settings[k]``, as ``cls(settings[k])`` would be); its ``update_batch(readings)`` takes a
:class:`NavigationBatch` of the flights still flying (``readings.flights``: their indices,
ascending; a flight that landed is never offered again) and returns their left and right
brakes as two arrays in that order. Flight k's commands must be those ``cls(settings[k])``
would give on the same readings one tick at a time: the fast path of ``landing_dispersion``
is checked against the one-flight path on that promise. A class without ``batch`` flies one
drop at a time, as it always did.
"""

from dataclasses import dataclass
from typing import Optional, Protocol, Sequence

import numpy as np

from .navigation import NavigationInputs, NavigationSettings


@dataclass(frozen=True)
class NavigationBatch:
    """The :class:`~.navigation.NavigationInputs` of several flights at one control tick.

    Every array has one row per flight in :attr:`flights` (the indices of the flights, as
    given to ``batch``); ``magnetic_field_t`` is (n, 3), the others (n,). ``time_s`` is the
    tick's simulated time, the same for every flight in lockstep; ``phase`` the published
    phase of each (:class:`~parafoil_sim.model.stepper.Phase` values). ``state_time_s``, when
    given, is each flight's own time (n,): the tick's but at a flight's last tick, its
    touchdown or the end of its glide, as the one-flight loop reads it then.
    """

    time_s: float
    flights: np.ndarray
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    altitude_m: np.ndarray
    velocity_east_mps: np.ndarray
    velocity_north_mps: np.ndarray
    velocity_up_mps: np.ndarray
    magnetic_field_t: np.ndarray
    static_pressure_pa: np.ndarray
    phase: np.ndarray
    state_time_s: Optional[np.ndarray] = None

    def __len__(self) -> int:
        return len(self.flights)

    def inputs(self, row: int) -> NavigationInputs:
        """The one-flight readings of row ``row`` (not flight index: ``flights[row]``)."""
        time_s = self.time_s if self.state_time_s is None else float(self.state_time_s[row])
        return NavigationInputs(
            time_s=time_s,
            latitude_deg=float(self.latitude_deg[row]),
            longitude_deg=float(self.longitude_deg[row]),
            altitude_m=float(self.altitude_m[row]),
            velocity_east_mps=float(self.velocity_east_mps[row]),
            velocity_north_mps=float(self.velocity_north_mps[row]),
            velocity_up_mps=float(self.velocity_up_mps[row]),
            magnetic_field_t=tuple(float(b) for b in self.magnetic_field_t[row]),
            static_pressure_pa=float(self.static_pressure_pa[row]),
            phase=str(self.phase[row]),
        )


class BatchController(Protocol):
    """Several flights' controllers stepped together (see the module's docstring)."""

    def update_batch(self, readings: NavigationBatch) -> tuple[np.ndarray, np.ndarray]:
        """Left and right brakes of ``readings.flights``, each (n,) in [0, 1], in that order."""


class OneAtATime:
    """A batch of one-flight controllers: each flight's own ``update``, in flight order.

    What a class without ``batch`` amounts to in lockstep; the lockstep loop's tests fly it
    against the one-flight loop, which it must match exactly.
    """

    def __init__(self, controllers: Sequence) -> None:
        self.controllers = list(controllers)

    def update_batch(self, readings: NavigationBatch) -> tuple[np.ndarray, np.ndarray]:
        """Each flight's ``update`` on its own row."""
        left, right = np.empty(len(readings)), np.empty(len(readings))
        for row, flight in enumerate(readings.flights):
            command = self.controllers[int(flight)].update(readings.inputs(row))
            left[row], right[row] = command.left, command.right
        return left, right


def batch_of(cls: type, settings: Sequence[NavigationSettings]) -> Optional[BatchController]:
    """``cls.batch(settings)`` when the class offers it, else None (fly one at a time)."""
    make = getattr(cls, 'batch', None)
    return None if make is None else make(list(settings))
