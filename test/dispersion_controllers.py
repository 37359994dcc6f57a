"""A user's controller for test_landing_dispersion, named ``dispersion_controllers:FullLeft``."""

from parafoil_sim.guidance.homing import BrakeCommand


class FullLeft:
    """Full left brake from the first tick: the canopy spirals down where it opened."""

    def __init__(self, settings) -> None:
        self.settings = settings

    def update(self, readings) -> BrakeCommand:
        return BrakeCommand(1.0, 0.0)
