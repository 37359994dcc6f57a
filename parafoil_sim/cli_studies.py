"""What the study tools share on their command line: the study options and where the draws run.

``landing_dispersion``, ``design_loads`` and ``sobol_study`` read a study (``--config``), draw
``--samples`` from one ``--seed`` and write a folder of results (``--out``). Their draws are
evaluated in chunks by :class:`StudyRunner`, in this process (the default, as before any
cluster) or on a ``dask.distributed`` cluster:

- ``--scheduler ADDRESS``: a running scheduler (``dask scheduler``, ``tcp://host:8786``) and
  its workers (``dask worker``), wherever they are;
- ``--cluster local:N``: a ``LocalCluster`` of N worker processes started here for the study
  and closed with it.

A chunk is :data:`DEFAULT_CHUNK_SIZE` draws or ``--chunk-size``; every draw's inputs and seeds
are drawn here, before any is sent, and each draw is evaluated on its own, so the results are
the same to the bit wherever and in whatever chunks they ran. The chunks go to the cluster
as tasks (the function named by its module, the study's settings and the chunk's rows); a
worker lost mid-study has its tasks run again by the scheduler on the others, and a task that
raised is retried :data:`RETRIES` times (a refusal of the study, which would only raise again,
is not). The progress bar counts the draws of the chunks done. Ctrl-C cancels the cluster's
tasks and closes what was started here; nothing is written. A chunk whose worker died more
often than the scheduler allows (``distributed.scheduler.allowed-failures``, Dask's
``KilledWorker``: a worker out of memory, or killed each time) ends the study in one line,
exit status 1, nothing written (:class:`~.cli.StudyFailed`).

Bad options (both ``--scheduler`` and ``--cluster``, a ``--cluster`` that is not ``local:N``,
a scheduler that does not answer) are refused in one line, exit status 2, before anything is
evaluated or written. dask is imported only when a cluster is asked for.
"""

import argparse
from dataclasses import dataclass, field
import logging
import os
from pathlib import Path
import re
import socket
from typing import Any, Callable, Optional, Sequence

from .cli import (
    add_out_option,
    ConfigError,
    int_option,
    OneLineParser,
    progress_bar,
    StudyFailed,
    UsageError,
)

#: Most worker processes of ``--cluster local:N``: four per core (more only queue for them).
MAX_LOCAL_WORKERS = 4 * (os.cpu_count() or 1)
#: How long a scheduler of ``--scheduler`` has to answer, s.
SCHEDULER_TIMEOUT_S = 10.0
#: Times a chunk that raised is run again by Dask (a lost worker's chunks are rescheduled
#: apart from these, up to ``distributed.scheduler.allowed-failures`` times).
RETRIES = 2
_LOCAL = re.compile(r'local:(\d{1,6})')


def study_parser(
    prog: str, description: str, config_help: str, samples_help: str, seed_help: str
) -> OneLineParser:
    """A study tool's command line with its first options: ``--config``, ``--samples``, ``--seed``.

    The tool adds its own, then :func:`add_run_options`.
    """
    parser = OneLineParser(prog=prog, description=description)
    parser.add_argument('--config', type=Path, default=None, help=config_help)
    parser.add_argument('--samples', default=None, help=samples_help)
    parser.add_argument('--seed', default=None, help=seed_help)
    return parser


def add_run_options(
    parser: argparse.ArgumentParser,
    default_out: str,
    default_chunk_size: int,
    json_help: Optional[str] = None,
    jobs_alias: bool = False,
) -> None:
    """Where the draws run: ``--scheduler``, ``--cluster``, ``--chunk-size``; the outputs.

    The outputs are those of :func:`add_output_options`.

    ``jobs_alias``: ``--jobs N`` as well, the earlier name of ``--cluster local:N`` (1: here).
    """
    parser.add_argument(
        '--scheduler',
        default=None,
        metavar='ADDRESS',
        help='evaluate the draws on a running dask.distributed scheduler, e.g. '
        'tcp://host:8786 (docs/dispersion.md, "Running on a cluster")',
    )
    parser.add_argument(
        '--cluster',
        default=None,
        metavar='local:N',
        help='evaluate the draws on a local cluster of N worker processes started for the study',
    )
    if jobs_alias:
        parser.add_argument(
            '--jobs',
            default=None,
            metavar='N',
            help='the same as --cluster local:N (1, the default: in this process)',
        )
    parser.add_argument(
        '--chunk-size',
        default=None,
        metavar='N',
        help=f'draws per task (default {default_chunk_size}); the results are the same for any',
    )
    parser.set_defaults(default_chunk_size=default_chunk_size)
    add_output_options(parser, default_out, json_help)


def add_output_options(
    parser: argparse.ArgumentParser, default_out: str, json_help: Optional[str] = None
) -> None:
    """``--out``, the ``--json`` print (when ``json_help``) and ``--no-progress``."""
    add_out_option(parser, default_out)
    if json_help is not None:
        parser.add_argument('--json', action='store_true', help=json_help)
    parser.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')


def samples_and_seed(
    args: argparse.Namespace,
    config: Any,
    default_samples: int,
    default_seed: int,
    minimum_samples: int = 1,
    maximum_samples: Optional[int] = None,
    why: str = '',
) -> tuple[int, int]:
    """``--samples`` and ``--seed``, else the configuration's, else the defaults.

    At least ``minimum_samples`` (at most ``maximum_samples``, ``why`` says why) and 0.
    """
    samples = int_option(
        args.samples,
        '--samples',
        default_samples if config.samples is None else config.samples,
        minimum_samples,
        maximum_samples,
        why,
    )
    seed = int_option(args.seed, '--seed', default_seed if config.seed is None else config.seed, 0)
    return samples, seed


@dataclass(frozen=True)
class RunPlace:
    """Where a study's chunks run: here (both None), a scheduler, or a local cluster."""

    scheduler: Optional[str] = None
    local_workers: Optional[int] = None
    chunk_size: int = 1

    @property
    def in_process(self) -> bool:
        """True when the draws are evaluated in this process."""
        return self.scheduler is None and self.local_workers is None


def run_place(args: argparse.Namespace) -> RunPlace:
    """The place of ``args``' ``--scheduler``, ``--cluster`` (``--jobs``), ``--chunk-size``.

    :class:`UsageError` for both a scheduler and a cluster, a ``--cluster`` that is not
    ``local:N`` with 1 <= N <= :data:`MAX_LOCAL_WORKERS`, a chunk size below 1. Nothing is
    contacted yet (:meth:`StudyRunner.__enter__` does).
    """
    chunk_size = int_option(args.chunk_size, '--chunk-size', args.default_chunk_size, 1)
    jobs = getattr(args, 'jobs', None)
    given = [
        name
        for name, value in (('--scheduler', args.scheduler), ('--cluster', args.cluster))
        if value is not None
    ] + (['--jobs'] if jobs is not None else [])
    if len(given) > 1:
        raise UsageError(
            f'{" and ".join(given)}: give one (a running scheduler, or a local cluster to start)'
        )
    if jobs is not None:
        workers = int_option(jobs, '--jobs', 1, 1, MAX_LOCAL_WORKERS, ' (4 per core)')
        return RunPlace(local_workers=workers if workers > 1 else None, chunk_size=chunk_size)
    if args.cluster is not None:
        match = _LOCAL.fullmatch(args.cluster)
        if match is None:
            raise UsageError(f'--cluster {args.cluster[:40]!r}: expected local:N (N processes)')
        workers = int(match[1])
        if not 1 <= workers <= MAX_LOCAL_WORKERS:
            raise UsageError(
                f'--cluster {args.cluster}: N from 1 to {MAX_LOCAL_WORKERS} (4 per core)'
            )
        return RunPlace(local_workers=workers, chunk_size=chunk_size)
    if args.scheduler is not None:
        address = args.scheduler.strip()
        if not address or len(address) > 200 or any(c.isspace() for c in address):
            raise UsageError(f'--scheduler {args.scheduler[:40]!r} is not an address')
        return RunPlace(scheduler=address, chunk_size=chunk_size)
    return RunPlace(chunk_size=chunk_size)


def _probe(address: str) -> None:
    """Refuse a TCP ``--scheduler`` where nothing listens, at once (Dask would retry).

    Dask's client retries a refused connection until its timeout; this says so in one line.
    """
    scheme, _, rest = address.rpartition('://')
    if scheme not in ('', 'tcp'):
        return  # tls://, ucx://...: Dask's own connection says
    host, _, port = rest.rpartition(':')
    if not host or not port.isdigit():
        raise UsageError(f'--scheduler {address[:60]}: expected tcp://HOST:PORT')
    try:
        socket.create_connection((host.strip('[]'), int(port)), SCHEDULER_TIMEOUT_S).close()
    except (OSError, ValueError) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else error
        raise UsageError(f'--scheduler {address}: no scheduler there ({reason})') from None


@dataclass(frozen=True)
class _Refused:
    """A refusal raised on a worker, sent back as a value so that Dask does not retry it."""

    error: Exception


def _run_chunk(function: Callable, *arguments: Any) -> Any:
    """The task of one chunk: ``function(*arguments)``, a refusal returned, not raised."""
    from .model.input_specs import InputError

    try:
        return function(*arguments)
    except (ConfigError, UsageError, InputError) as error:
        return _Refused(error)


@dataclass
class StudyRunner:
    """Evaluates a study's chunks where :class:`RunPlace` says, with the progress bar.

    A context manager: entering connects to the scheduler or starts the local cluster
    (:class:`UsageError` when no scheduler answers), leaving closes what was started here
    and the bar. :meth:`map` may be called several times (``sobol_study --convergence``).
    """

    place: RunPlace
    prog: str = ''
    total: int = 0
    no_progress: bool = True
    bar: Any = field(default=None, init=False)
    _client: Any = field(default=None, init=False)
    _cluster: Any = field(default=None, init=False)

    def __enter__(self) -> 'StudyRunner':
        if not self.place.in_process:
            self._connect()
        self.bar = progress_bar(self.total, self.prog, disabled=self.no_progress)
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self.bar is not None:
            self.bar.close()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def _connect(self) -> None:
        from distributed import Client, LocalCluster

        if self.place.local_workers is not None:
            self._cluster = LocalCluster(
                n_workers=self.place.local_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,  # a worker stopped by Ctrl-C: no traceback
            )
            self._client = Client(self._cluster)
            return
        address = self.place.scheduler
        _probe(address)
        logging.getLogger('distributed').setLevel(logging.ERROR)
        try:
            self._client = Client(address, timeout=f'{SCHEDULER_TIMEOUT_S}s')
        except (OSError, ValueError, TypeError) as error:  # TimeoutError is an OSError
            raise UsageError(
                f'--scheduler {address}: no scheduler answered within'
                f' {SCHEDULER_TIMEOUT_S:g} s ({type(error).__name__})'
            ) from None

    def progress(self, done: int) -> None:
        """Count ``done`` draws on the bar."""
        if self.bar is not None:
            self.bar.update(done)

    def map(
        self, function: Callable, common: Sequence[Any], columns: Sequence[Any], count: int
    ) -> list:
        """``function(*common, *chunk of each column, progress)`` for each chunk, in order.

        ``columns`` are sliced along their first axis in chunks of the place's chunk size
        (``count`` rows). In this process ``progress`` is the bar's counter (the function
        counts its draws as it goes); on a cluster it is None and the bar counts each chunk
        done. A refusal raised by ``function`` is raised here.
        """
        step = self.place.chunk_size
        bounds = [(start, min(start + step, count)) for start in range(0, count, step)]
        if self._client is None:
            return [
                function(*common, *(c[start:stop] for c in columns), self.progress)
                for start, stop in bounds
            ]
        return self._map_on_cluster(function, common, columns, bounds)

    def _map_on_cluster(self, function, common, columns, bounds) -> list:
        from distributed import as_completed, KilledWorker

        client = self._client
        futures = [
            client.submit(
                _run_chunk,
                function,
                *common,
                *(c[start:stop] for c in columns),
                None,
                pure=False,
                retries=RETRIES,
            )
            for start, stop in bounds
        ]
        index = {future.key: k for k, future in enumerate(futures)}
        results: list = [None] * len(futures)
        try:
            for future in as_completed(futures):
                k = index[future.key]
                try:
                    result = future.result()
                except KilledWorker:
                    start, stop = bounds[k]
                    raise StudyFailed(
                        f'the chunk of draws {start} to {stop - 1} lost its worker process more'
                        ' often than the scheduler allows (KilledWorker: out of memory, or'
                        ' killed?)'
                    ) from None
                if isinstance(result, _Refused):
                    raise result.error
                results[k] = result
                self.progress(bounds[k][1] - bounds[k][0])
        except BaseException:  # Ctrl-C, a refusal, a failed chunk: nothing more is computed
            client.cancel(futures)
            raise
        return results
