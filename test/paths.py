"""Where the tests find the repository and their own helper files (no tests in here).

The test files live in folders that mirror the package (``test/model/``, ``test/node/``, ...);
the helpers they share (``node_helpers.py``, ``oracle.py``, ...) stay in ``test/``, which the
root ``conftest.py`` puts on ``sys.path``.
"""

from pathlib import Path

#: ``test/``: the shared helpers, ``live_client/``, ``mutation/``.
TEST_DIR = Path(__file__).resolve().parent
#: The repository: ``config/``, ``docs/``, ``parafoil_sim/``.
REPO = TEST_DIR.parent
