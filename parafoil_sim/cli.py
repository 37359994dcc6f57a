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

import argparse
import enum
import os
from pathlib import Path
import sys
from typing import Any, Callable, Iterable, Mapping, NoReturn, Optional

#: A long run shows its progress bar only after this many seconds, s.
PROGRESS_DELAY_S = 1.0
#: The most digits an integer option is read with (Python refuses to read more than 4300).
MAX_INTEGER_DIGITS = 100


class ExitStatus(enum.IntEnum):
    """Exit status of every parafoil_sim executable."""

    OK = 0
    FAILED = 1
    BAD_INPUT = 2
    UNREACHABLE = 3
    DISK_FULL = 4
    INTERRUPTED = 130


class StudyFailed(RuntimeError):
    """A study that could not finish for a reason outside its input (its cluster's workers died).

    Printed as one line, exit status 1 (:attr:`ExitStatus.FAILED`); nothing is written.
    """


class UsageError(ValueError):
    """Bad input on a command line: printed as one line, exit status 2."""


class ConfigError(ValueError):
    """A configuration file that cannot be run; the message says which entry and why (exit 2)."""


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2.

    argparse's own ``error`` prints the whole usage first (11 lines for simulate_opening).
    """

    def error(self, message: str) -> NoReturn:
        """Print ``prog: error: message (see prog --help)`` and exit 2."""
        self.exit(
            ExitStatus.BAD_INPUT, f'{self.prog}: error: {message} (see {self.prog} --help)\n'
        )


def read_yaml_file(path: Path, what: str) -> Any:
    """The parsed YAML document of ``path``, or :class:`ConfigError` in one line.

    The one reader of every YAML input (a conditions table, a study configuration): a file
    that cannot be read, is not UTF-8 text (a binary file) or is not YAML is refused with
    the file, ``what`` it should be and the first problem, with its line and column.
    """
    import yaml  # here: a command that reads no YAML does not import it

    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as error:
        raise ConfigError(f'cannot read {what} {path}: {error.strerror}') from None
    except UnicodeDecodeError as error:
        raise ConfigError(f'{path} is not a {what}: not UTF-8 text (byte {error.start})') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ConfigError(f'{path} is not valid YAML: {_yaml_problem(error)}') from None


def load_config_file(path: Path, what: str, build: Callable[[Any], Any]) -> Any:
    """The configuration ``build(document)`` makes of the YAML file ``path`` (``what`` it is).

    Every refusal (:class:`ConfigError`) names the file first: ``path: entry ...``.
    """
    document = read_yaml_file(Path(path), what)
    try:
        return build(document)
    except ConfigError as error:
        raise ConfigError(f'{path}: {error}') from None


def _yaml_problem(error: Exception) -> str:
    """One line for a PyYAML error: the problem and where (its own text spans 4 to 11 lines)."""
    problem = getattr(error, 'problem', None)
    mark = getattr(error, 'problem_mark', None)
    if problem is None:
        return ' '.join(str(error).split())
    context = getattr(error, 'context', None)
    where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark is not None else ''
    return f'{problem}{where}' + (f' ({context})' if context else '')


def memory_bytes() -> int:
    """Physical memory of this machine, bytes."""
    return os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES')


def check_fits_in_memory(option: str, count: int, bytes_each: int) -> None:
    """Raise :class:`UsageError` if ``count`` items of ``bytes_each`` cannot fit in memory.

    Refused before anything is allocated, naming the largest count that fits (half of the
    physical memory: the arrays are not the only thing in the process).
    """
    limit = memory_bytes() // 2 // max(bytes_each, 1)
    if count > limit:
        raise UsageError(
            f'{option} {count} needs {count * bytes_each / 1e9:.3g} GB for its arrays; at most'
            f" {limit} fit in half of this machine's {memory_bytes() / 1e9:.3g} GB of memory"
        )


def run_tool(
    prog: str, body: Callable[[argparse.Namespace], int], args: argparse.Namespace
) -> int:
    """Run an offline tool's ``body(args)``: its exit status, or a refusal in one line.

    Bad input (:class:`UsageError`, :class:`ConfigError`, a model input's ``InputError``)
    prints ``prog: error: why`` and gives exit 2; Ctrl-C prints that nothing was written and
    gives 130; a study that could not finish (:class:`StudyFailed`) prints why and gives 1.
    The tools write their results only at the end, so none of these leaves anything behind.
    """
    from .model.input_specs import InputError

    try:
        return body(args)
    except (UsageError, ConfigError, InputError) as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    except KeyboardInterrupt:
        print(f'{prog}: interrupted; nothing written', file=sys.stderr)
        return ExitStatus.INTERRUPTED
    except StudyFailed as error:
        print(f'{prog}: failed: {error}; nothing written', file=sys.stderr)
        return ExitStatus.FAILED


def int_option(
    text: Optional[str],
    option: str,
    default: int,
    minimum: int,
    maximum: Optional[int] = None,
    why: str = '',
) -> int:
    """The integer of option ``option`` given as ``text`` (``default`` when None).

    At least ``minimum`` and, when given, at most ``maximum`` (``why`` says why, in the
    refusal). A text of more than :data:`MAX_INTEGER_DIGITS` digits is refused unread.
    """
    if text is None:
        return default
    if len(text) > MAX_INTEGER_DIGITS:
        raise UsageError(f'{option} {text[:20]}...: more than {MAX_INTEGER_DIGITS} digits')
    try:
        value = int(text)
    except ValueError:
        raise UsageError(f'{option} {text!r} is not an integer') from None
    if value < minimum:
        raise UsageError(f'{option} {value} must be >= {minimum}')
    if maximum is not None and value > maximum:
        raise UsageError(f'{option} {value}: at most {maximum}{why}')
    return value


def refuse_unknown_keys(document: Mapping, known: Iterable[str]) -> None:
    """Refuse a configuration's top-level key that is not ``known``, naming the known ones."""
    unknown = sorted(set(document) - set(known))
    if unknown:
        raise ConfigError(f'unknown key {unknown[0]!r}; known: {", ".join(sorted(known))}')


def add_out_option(parser: argparse.ArgumentParser, default: Optional[str]) -> None:
    """The ``--out`` directory of a tool that writes results (required when no default).

    :func:`refuse_results_dir` is its rule: what it holds is never overwritten.
    """
    if default is None:
        parser.add_argument(
            '--out', type=Path, required=True, help='output directory; refused if it holds results'
        )
        return
    parser.add_argument(
        '--out',
        type=Path,
        default=Path(default),
        help=f'output directory (default: {default}); refused if it holds results',
    )


def config_integer(
    document: Mapping,
    key: str,
    minimum: int,
    default: Optional[int] = None,
    maximum: Optional[int] = None,
    why: str = '',
) -> Optional[int]:
    """The integer ``document[key]`` (``default`` when absent), at least ``minimum``.

    And, when given, at most ``maximum`` (``why`` says why, in the refusal). The rule of every
    configuration file's counts and seeds; :class:`ConfigError` otherwise.
    """
    value = document.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f'{key} = {_short(value)} must be an integer >= {minimum}')
    if maximum is not None and value > maximum:
        raise ConfigError(f'{key} = {_short(value)}: at most {maximum}{why}')
    return value


def _short(value: Any) -> str:
    """``repr(value)`` in at most 40 characters (an integer of a million digits is one value)."""
    if isinstance(value, int) and value.bit_length() > 128:
        return f'an integer of about {int(value.bit_length() * 0.30103) + 1} digits'
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + '...'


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


def refuse_results_dir(out: Path, names: Iterable[str], patterns: Iterable[str] = ()) -> None:
    """Refuse an ``--out`` that is a file, whose folder is missing, or that holds results.

    Results are the files ``names`` and those matching ``patterns``. The rule of the tools
    that write a directory of results: nothing is ever overwritten.
    """
    if out.exists() and not out.is_dir():
        raise UsageError(f'--out {out} exists and is not a directory')
    if not out.exists() and not out.resolve().parent.is_dir():
        raise UsageError(f'--out {out}: the folder {out.resolve().parent} does not exist')
    if out.is_dir():
        present = [name for name in names if (out / name).exists()]
        for pattern in patterns:
            present += sorted(p.name for p in out.glob(pattern))
        if present:
            raise UsageError(
                f'--out {out} already holds results ({", ".join(present)}); '
                'choose a new directory or remove them; nothing was overwritten'
            )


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
