"""What every parafoil_sim command line shares: exit statuses, option names, the output rule.

Pure Python (no ROS, no numpy), so any command imports it at no cost.

Exit statuses, one list for every executable (README "Exit statuses"):

- ``OK`` (0): done.
- ``FAILED`` (1): the work ran and did not succeed: a solver or a fit that did not converge,
  a deploy the node refused, a drop that was aborted.
- ``BAD_INPUT`` (2): refused before anything was computed or written: a bad option, input,
  parameter, configuration file or output path. The message names it.
- ``UNREACHABLE`` (3): the node did not answer (``deploy``).
- ``DISK_FULL`` (4): the recorder ran out of space; the file is readable up to its last
  complete chunk.
- ``INTERRUPTED`` (130): stopped by SIGINT before it finished (the shell's 128 + 2).
"""

import enum
from pathlib import Path
import sys
from typing import Any, Iterable, Optional

#: A long run shows its progress bar only after this many seconds, s.
PROGRESS_DELAY_S = 1.0


class ExitStatus(enum.IntEnum):
    """Exit status of every parafoil_sim executable."""

    OK = 0
    FAILED = 1
    BAD_INPUT = 2
    UNREACHABLE = 3
    DISK_FULL = 4
    INTERRUPTED = 130


class UsageError(ValueError):
    """Bad input on a command line: printed as one line, exit status 2."""


class ConfigError(ValueError):
    """A configuration file that cannot be run; the message says which entry and why (exit 2)."""


def installed_config_path(name: str) -> Path:
    """``config/<name>`` as installed (ament index, install prefix), else the source copy.

    The share directory of the ament index first, then ``share/parafoil_sim/config`` and
    ``config`` above this file (an install prefix, the source tree); ``config/<name>``
    relative to the working directory when none holds it.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory('parafoil_sim')) / 'config')
    except Exception:  # no ament index in this environment: try the other places
        pass
    for parent in Path(__file__).resolve().parents:
        candidates.append(parent / 'share' / 'parafoil_sim' / 'config')
        candidates.append(parent / 'config')
    for directory in candidates:
        if (directory / name).is_file():
            return directory / name
    return Path('config') / name


def option_name(input_name: str) -> str:
    """Command-line option of a model input: ``load_mass_kg`` -> ``--load-mass-kg``."""
    return '--' + input_name.replace('_', '-')


def refuse_existing_outputs(paths: Iterable[Path]) -> None:
    """Raise :class:`UsageError` if any output exists, or if its folder does not.

    The one output rule of every tool that writes: an existing file is never overwritten,
    and nothing is written when any output would be refused.
    """
    for path in paths:
        if path is None:
            continue
        path = Path(path)
        parent = path.resolve().parent
        if not parent.is_dir():
            raise UsageError(f'output directory {parent} does not exist')
        if path.is_dir():
            raise UsageError(f'output {path} is a directory')
        if path.exists():
            raise UsageError(f'output {path} exists; nothing was overwritten')


def progress_bar(total: int, program: str, disabled: bool = False) -> Optional[Any]:
    """A tqdm bar on stderr counting ``total`` drops, shown only on a terminal; None if off.

    Hidden when stderr is not a terminal and for runs shorter than :data:`PROGRESS_DELAY_S`.
    tqdm is imported here, so a command that shows no bar does not pay for it.
    """
    if disabled:
        return None
    from tqdm import tqdm

    return tqdm(
        total=total,
        unit='drop',
        unit_scale=True,
        file=sys.stderr,
        delay=PROGRESS_DELAY_S,
        disable=None,  # hidden when stderr is not a terminal
        desc=program,
        leave=False,
    )
