"""What a controller in the loop is: sensor readings in, brakes out.

Anything with ``update(readings) -> BrakeCommand`` can fly the canopy, offline
(:func:`parafoil_sim.guidance.flight.fly_guided`) and through ROS (``homing_guidance``); a
user's own class is named ``module:Class`` and built with the stack's
:class:`~.navigation.NavigationSettings`. :class:`HomingController` is the reference: the
navigation filter and the homing law, one tick at a time.
"""

import importlib
from typing import Optional, Protocol

from ..model.input_specs import InputSpec
from .homing import BrakeCommand, HomingGains, HomingGuidance
from .navigation import NavigationFilter, NavigationInputs, NavigationSettings

#: The rate a controller runs at, offline (landing_dispersion's ``control_rate_hz``) and in
#: the ``homing_guidance`` node: one bound for both.
CONTROL_RATE_SPEC = InputSpec(
    'control_rate_hz', 10.0, 0.0, 1000.0, 'Hz', 'rate of the controller', lower_open=True
)


class Controller(Protocol):
    """A guidance and control law in the loop."""

    def update(self, readings: NavigationInputs) -> BrakeCommand:
        """The brakes for this control tick."""


class HomingController:
    """The reference controller: :class:`NavigationFilter` then :class:`HomingGuidance`."""

    def __init__(self, settings: NavigationSettings, gains: Optional[HomingGains] = None):
        self.navigation = NavigationFilter(settings)
        self.law = HomingGuidance(gains)

    def update(self, readings: NavigationInputs) -> BrakeCommand:
        """Navigate, then steer; the law's air estimate feeds the next tick's compass."""
        command = self.law.update(self.navigation.update(readings))
        wind = self.law.wind
        if wind is not None:
            self.navigation.set_air_estimate(wind.airspeed_mps, wind.east_mps, wind.north_mps)
        return command

    def take_notices(self) -> list:
        """The law's messages since the last call (each said once)."""
        return self.law.take_notices()


def load_controller_class(spec: str) -> type:
    """The class named ``module:Class``; ValueError naming what is missing."""
    module_name, _, class_name = spec.partition(':')
    if not module_name or not class_name:
        raise ValueError(f'controller {spec!r}: give it as module:Class')
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f'controller {spec!r}: cannot import {module_name}: {error}') from None
    except Exception as error:  # a user's module: a syntax error, or anything it raises
        raise ValueError(
            f'controller {spec!r}: importing {module_name} raised {one_line(error)}'
        ) from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type) or not callable(getattr(cls, 'update', None)):
        raise ValueError(f'controller {spec!r}: no class {class_name} with update() there')
    return cls


def one_line(error: BaseException) -> str:
    """``Type: message`` of an exception a user's code raised, its message on one line."""
    text = ' '.join(str(error).split())
    return f'{type(error).__name__}: {text}' if text else type(error).__name__
