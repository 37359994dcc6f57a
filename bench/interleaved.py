"""Time several runs side by side (no benchmark in here): each once to load its compiled code,
then ``repeats`` rounds of all of them in turn, so that a drift of the machine's speed falls
on every run alike. Quote the medians and their ratios, measured in one process."""

import time
from typing import Callable


def time_interleaved(runs: dict[str, Callable[[], object]], repeats: int) -> dict[str, list]:
    """Wall seconds of every round of each run, by name."""
    for run in runs.values():  # load the compiled code
        run()
    times: dict[str, list] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return times
