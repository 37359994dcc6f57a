"""The model inputs as command-line options, shared by every tool that takes them.

Every model input of :data:`INPUT_SPECS` becomes an option named like it
(``--load-mass-kg``), read as text so that the model's own check names the input in its
message (``load_mass_kg = 'two' is not a number``). Used by ``simulate_opening`` and
``calibrate_opening``; pure Python beside the model (no ROS, no plotting).
"""

import argparse
from typing import Any, Iterable, Optional

from .cli import option_name
from .model.input_specs import DESCENT_MODELS
from .model.parameters import INPUT_SPECS, InputError, InputSpec


def add_input_options(parser: argparse.ArgumentParser, title: str, help_suffix: str = '') -> None:
    """Add one ``--name X`` option per model input, in a group called ``title``."""
    add_spec_options(parser.add_argument_group(title), INPUT_SPECS, help_suffix)


def add_spec_options(group: Any, specs: Iterable[InputSpec], help_suffix: str = '') -> None:
    """Add one ``--name X`` option (a string, checked later) per spec to an argument group."""
    for spec in specs:
        group.add_argument(
            option_name(spec.name),
            dest=spec.name,
            type=str,
            default=None,
            metavar='X',
            help=f'{spec.description}, {spec.unit_label}, {spec.bound_text()} '
            f'(default {spec.default:g}){help_suffix}',
        )


def number(name: str, text: str) -> float:
    """``text`` as a float, or :class:`InputError` naming ``name``."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise InputError(f'{name} = {text!r} is not a number') from None


def input_overrides(args: argparse.Namespace) -> dict[str, float]:
    """The model inputs given on the command line, as numbers (not yet bound-checked)."""
    given = {s.name: getattr(args, s.name) for s in INPUT_SPECS}
    return {name: number(name, text) for name, text in given.items() if text is not None}


def add_descent_model_option(
    parser: argparse.ArgumentParser, default: Optional[str], default_text: str
) -> None:
    """Add ``--descent-model NAME`` (checked later, by ``check_descent_model``).

    ``default`` is the value when it is not given (None: the tool's configuration decides),
    ``default_text`` what the help says of it.
    """
    parser.add_argument(
        '--descent-model',
        type=str,
        default=default,
        metavar='NAME',
        help=f'the descent after full opening, one of {", ".join(DESCENT_MODELS)} '
        f'(docs/rigid_body.md; default {default_text})',
    )
