"""What every figure of the package shares: matplotlib's Agg backend, and saving a figure whole.

The tools that draw with pyplot (``simulate_opening``, ``calibrate_opening``,
``design_loads``, the docs' figure scripts) import it, so they draw headless and never leave
half a PNG.
"""

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402


def save_figure(fig, path: Path) -> Path:
    """Save ``fig`` as PNG through a temporary file renamed when complete, and close it."""
    path = Path(path)
    tmp = path.with_name(path.stem + '.tmp' + path.suffix)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path


def figure_directory(argv: Sequence[str], default: str = 'docs/img') -> Path:
    """The directory a figure script writes into: its one argument (default ``docs/img``)."""
    directory = Path(argv[0] if argv else default)
    directory.mkdir(parents=True, exist_ok=True)
    return directory
