"""The study command's second process: the compiled batch and the figures, loaded meanwhile.

A study command spends most of its first second importing, one library after the other:
SALib's own imports (scipy.stats, pandas) about 0.6 s, numba's start-up with the compiled
model about 0.4 s and matplotlib about 0.3 s. :class:`StudyWorker` starts a worker process
that loads the compiled model and matplotlib on the second core while the command imports
SALib and draws its design on the first. The drops are then sent to it in chunks (the
progress follows the chunks as they come back), and the figures are drawn there. The worker
runs :func:`parafoil_sim.model.batch.peak_forces` itself, so its numbers are those of the
batch in process, to the bit (the tests compare them).

The inputs are checked in the command's process before anything is sent, so bad input is
refused with the batch's own message. A worker that dies is reported as
:class:`WorkerError`.

The worker is forked where the platform can (:data:`START_METHOD`). A spawned one starts a
fresh interpreter and imports the command's modules again (0.3 to 0.4 s measured, which left
it behind the command), and imports the ``__main__`` module of whatever started it. The fork
is taken before the command has started a thread of its own (numpy's BLAS pool only, which
OpenBLAS re-creates in the child), and nothing that numba or matplotlib set up is forked: the
command's process imports neither.
"""

import importlib
import multiprocessing
from multiprocessing.connection import Connection
import signal
from typing import Callable, Optional, Sequence

import numpy as np

from ..model.batch import (
    BatchPeaks,
    checked_samples,
    DEFAULT_CHUNK_SIZE,
    PAPER_STUDY_INPUTS,
    peak_forces,
)
from ..model.parameters import DEFAULT_GLIDE_DURATION_S, OpeningInputs
from ..model.warm_up import warm_up_batch

#: How the worker is started: forked (see the module's notes), else spawned.
START_METHOD = 'fork' if 'fork' in multiprocessing.get_all_start_methods() else 'spawn'
#: What the worker loads for the figures (the study's plots draw by Agg, without pyplot).
FIGURE_MODULES = ('matplotlib.figure', 'matplotlib.backends.backend_agg')


class WorkerError(RuntimeError):
    """The worker process ended before it returned what was sent to it."""


def _serve(connection: Connection, commands_end: Connection, modules: Sequence[str]) -> None:
    # The worker: numba's start-up and the cached machine code of the batch (one drop loads
    # it), the modules asked for, then one reply per request until the command hangs up.
    # A forked worker holds a copy of the command's end of the pipe: closed here, so that the
    # worker reads end-of-file as soon as the command has gone, however it went. Ctrl-C is
    # the command's to handle (it ends the worker); SIGINT is blocked from the fork on.
    commands_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    warm_up_batch()
    for name in modules:
        importlib.import_module(name)
    while True:
        try:
            function, args = connection.recv()
        except EOFError:
            return
        try:
            reply = ('ok', function(*args))
        except Exception as error:  # raised again in the command
            reply = ('error', error)
        try:
            connection.send(reply)
        except OSError:  # the command has gone (killed): nobody to answer
            return


def _chunk_peaks(
    x: np.ndarray, names: Sequence[str], base: OpeningInputs, glide_duration_s: float
) -> np.ndarray:
    result = peak_forces(x, names=names, base=base, glide_duration_s=glide_duration_s)
    return np.stack([result.peak_force_n, result.peak_time_s])


class StudyWorker:
    """A worker process, started now, that evaluates the batch and runs functions.

    Parameters
    ----------
    modules
        Modules the worker imports once the model is loaded (default: matplotlib's Figure
        and Agg, for the figures).

    Use as a context manager, or call :meth:`close`: the worker ends with it.
    """

    def __init__(self, modules: Sequence[str] = FIGURE_MODULES) -> None:
        context = multiprocessing.get_context(START_METHOD)
        self._connection, theirs = context.Pipe()
        self._process = context.Process(
            target=_serve,
            args=(theirs, self._connection, tuple(modules)),
            name='study-worker',
            daemon=True,
        )
        # The worker inherits the blocked SIGINT, so a Ctrl-C during its start cannot stop it
        # before it ignores SIGINT; one that comes meanwhile reaches the command on unblock.
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            self._process.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        theirs.close()

    def __enter__(self) -> 'StudyWorker':
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """End the worker at once (it holds nothing: every reply has been received)."""
        self._connection.close()
        self._process.kill()
        self._process.join()

    def call(self, function: Callable, *args):
        """``function(*args)`` run in the worker (a module-level function, picklable args).

        An exception raised there is raised here; a worker that has ended raises
        :class:`WorkerError`.
        """
        try:
            self._connection.send((function, args))
            status, value = self._connection.recv()
        except (EOFError, OSError) as error:
            code = self._process.exitcode
            raise WorkerError(
                f'the study worker process ended (exit code {code}): {error!r}'
            ) from None
        if status == 'error':
            raise value
        return value

    def peak_forces(
        self,
        samples: np.ndarray,
        names: Sequence[str] = PAPER_STUDY_INPUTS,
        base: Optional[OpeningInputs] = None,
        glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        progress: Optional[Callable[[int], None]] = None,
    ) -> BatchPeaks:
        """As :func:`~parafoil_sim.model.batch.peak_forces`, computed by the worker."""
        base = OpeningInputs() if base is None else base
        x = checked_samples(samples, names, base)
        step = max(int(chunk_size), 1)
        out = np.empty((2, len(x)))
        for start in range(0, len(x), step):
            chunk = x[start : start + step]
            out[:, start : start + len(chunk)] = self.call(
                _chunk_peaks, chunk, list(names), base, glide_duration_s
            )
            if progress is not None:
                progress(len(chunk))
        return BatchPeaks(peak_force_n=out[0].copy(), peak_time_s=out[1].copy())
