"""The mutation rows of `make mutate` still point at the code they mutate.

`make mutate` is not part of `make test` (it runs the model tests once per mutant); this check
is: a row whose snippet is not in its file exactly once would be refused there (exit 2), so a
refactor that moves or duplicates the code a row targets fails here, at once.
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent / 'mutation'))
from claim_mutants import CLAIM_MUTANTS  # noqa: E402
from mutants import MUTANTS  # noqa: E402
from run_mutants import check_snippets  # noqa: E402


def test_every_mutant_snippet_is_in_its_file_exactly_once():
    assert check_snippets(MUTANTS) == []


def test_every_claim_mutant_snippet_is_in_its_file_exactly_once():
    assert check_snippets(CLAIM_MUTANTS) == []
