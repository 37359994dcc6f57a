"""What the command-line tools write: CSV cells, files and folders written whole, JSON values.

A CSV is renamed into place when complete; a tool's folder of results appears only when
every file of it is written (:func:`write_results_whole`).
"""

import csv
import os
from pathlib import Path
import secrets
import shutil
from typing import Any, Callable, Iterable, Mapping


def cell(value: Any) -> Any:
    """A CSV cell: floats to 9 significant digits, None blank."""
    if value is None:
        return ''
    return f'{value:.9g}' if isinstance(value, float) else value


def write_csv(path: Path, header: Iterable[str], rows: Iterable[Iterable[Any]]) -> None:
    """Write a CSV through a temporary file in the same folder, renamed when complete."""
    path = Path(path)
    tmp = path.with_name(path.name + '.tmp')
    try:
        with tmp.open('w', newline='') as stream:
            writer = csv.writer(stream)
            writer.writerow(list(header))
            for row in rows:
                writer.writerow([cell(v) for v in row])
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def jsonable(values: Mapping[str, Any]) -> dict[str, Any]:
    """Convert numpy scalars to Python floats, for ``json.dumps``."""
    return {k: (float(v) if hasattr(v, 'dtype') else v) for k, v in values.items()}


def write_results_whole(out: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(folder)`` on a new hidden folder, then move what it wrote into ``out``.

    The results of a tool appear together or not at all: when ``write`` raises (a figure
    that cannot be drawn, a full disk), the hidden folder is removed, ``out`` is as it was
    (not even created) and a rerun into it is not refused. The folder is made beside ``out``
    (inside it, when it exists), so the moves are renames on one file system. ``out``'s
    parent must exist (:func:`parafoil_sim.cli.refuse_results_dir` checked it).
    """
    out = Path(out)
    home = out if out.is_dir() else out.resolve().parent
    # os.mkdir, not tempfile.mkdtemp: the folder becomes ``out``, with the umask's mode
    staging = home / f'.{out.name}.partial-{os.getpid()}-{secrets.token_hex(4)}'
    staging.mkdir()
    try:
        write(staging)
        if not out.exists():
            staging.rename(out)
            return
        for path in sorted(staging.iterdir()):
            path.replace(out / path.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
