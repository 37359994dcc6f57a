"""Users' controllers for the dispersion tests, named ``dispersion_controllers:FullLeft`` etc.

``FullLeft`` and ``OneFlightHoming`` fly one drop at a time; ``BatchedHoming`` and the
failing ``Batch*`` offer ``batch``, so ``landing_dispersion`` flies them on its lockstep fast
path (as it flies the reference ``HomingController``, whose ``batch`` is its compiled law).
"""

import math
import types

import numpy as np

from parafoil_sim.guidance.batch import OneAtATime
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.homing import BrakeCommand


class FullLeft:
    """Full left brake from the first tick: the canopy spirals down where it opened."""

    def __init__(self, settings) -> None:
        self.settings = settings

    def update(self, readings) -> BrakeCommand:
        return BrakeCommand(1.0, 0.0)


class OneFlightHoming(HomingController):
    """The reference controller without ``batch``: ``landing_dispersion`` flies it one draw at
    a time (``fly_guided``), the path every user's one-flight controller takes."""

    batch = None


class BatchedHoming(HomingController):
    """The reference controller offering ``batch``: the one-flight controllers in lockstep.

    ``landing_dispersion`` flies it on the fast path (the lockstep loop), which must land each
    draw where the reference controller lands it one flight at a time.
    """

    @classmethod
    def batch(cls, settings):
        return OneAtATime([HomingController(s) for s in settings])


class _Held:
    def __init__(self, left: float, right: float) -> None:
        self.left, self.right = left, right

    def update_batch(self, readings):
        return np.full(len(readings), self.left), np.full(len(readings), self.right)


class BatchOutOfRange(BatchedHoming):
    """A batch whose left brake is 1.5: the lockstep loop refuses it."""

    @classmethod
    def batch(cls, settings):
        return _Held(1.5, 0.0)


class BatchNaN(BatchedHoming):
    """A batch whose right brake is NaN."""

    @classmethod
    def batch(cls, settings):
        return _Held(0.0, math.nan)


class BatchReturnsNone(BatchedHoming):
    """A batch whose update_batch returns None: not brakes."""

    @classmethod
    def batch(cls, settings):
        return types.SimpleNamespace(update_batch=lambda readings: None)
