"""The study command's worker process: the batch's numbers to the bit, errors brought back."""

import numpy as np
import pytest

from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.parameters import InputError, OpeningInputs
from parafoil_sim.study.worker import StudyWorker, WorkerError

NAMES = ('load_mass_kg', 'canopy_area_m2', 'deploy_speed_mps')


def _samples(n):
    rng = np.random.default_rng(7)
    return np.column_stack(
        [rng.uniform(200.0, 400.0, n), rng.uniform(40.0, 90.0, n), rng.uniform(30.0, 60.0, n)]
    )


def test_the_worker_returns_the_batch_in_process_to_the_bit():
    x = _samples(50)
    base = OpeningInputs(deploy_altitude_m=2000.0)
    here = peak_forces(x, names=NAMES, base=base, glide_duration_s=5.0)
    done = []
    with StudyWorker(modules=()) as worker:
        there = worker.peak_forces(
            x, names=NAMES, base=base, glide_duration_s=5.0, chunk_size=16, progress=done.append
        )
    np.testing.assert_array_equal(there.peak_force_n, here.peak_force_n)
    np.testing.assert_array_equal(there.peak_time_s, here.peak_time_s)
    assert done == [16, 16, 16, 2]  # progress follows the chunks


def test_bad_input_is_refused_before_anything_is_sent():
    x = _samples(4)
    x[2, 0] = -5.0
    with StudyWorker(modules=()) as worker:
        with pytest.raises(InputError, match='row 2') as refused:
            worker.peak_forces(x, names=NAMES)
        with pytest.raises(InputError) as in_process:
            peak_forces(x, names=NAMES)
    assert str(refused.value) == str(in_process.value)


def test_an_exception_in_the_worker_is_raised_in_the_caller():
    with StudyWorker(modules=()) as worker:
        with pytest.raises(ZeroDivisionError):
            worker.call(divmod, 1, 0)
        assert worker.call(divmod, 7, 2) == (3, 1)  # and the worker goes on


def test_a_worker_that_has_died_is_reported():
    worker = StudyWorker(modules=())
    try:
        worker._process.kill()
        worker._process.join()
        with pytest.raises(WorkerError, match='ended'):
            worker.peak_forces(_samples(3), names=NAMES)
    finally:
        worker.close()


def test_the_worker_ends_when_the_command_is_gone_without_closing_it():
    """A command that dies (killed, os._exit) leaves no worker behind waiting for it."""
    from pathlib import Path
    import subprocess
    import sys
    import time

    code = (
        'import os; from parafoil_sim.study.worker import StudyWorker; '
        'w = StudyWorker(modules=()); print(w._process.pid, flush=True); os._exit(0)'
    )
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    pid = int(done.stdout.split()[-1])
    stat = Path(f'/proc/{pid}/stat')
    deadline = time.monotonic() + 60.0
    while stat.exists() and time.monotonic() < deadline:
        if stat.read_text().rsplit(')', 1)[1].split()[0] == 'Z':
            break
        time.sleep(0.05)  # polling for the condition: the orphaned worker has exited
    assert not stat.exists() or stat.read_text().rsplit(')', 1)[1].split()[0] == 'Z', pid
