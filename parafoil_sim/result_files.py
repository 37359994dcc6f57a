"""What the command-line tools write: CSV cells, a CSV written whole, values ready for JSON."""

import csv
from pathlib import Path
from typing import Any, Iterable, Mapping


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
