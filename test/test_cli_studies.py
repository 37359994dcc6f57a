"""The study tools on a real Dask cluster (issue 27): ``dask scheduler`` and two ``dask worker``
processes from the venv, on localhost; ``landing_dispersion --scheduler`` and ``design_loads
--scheduler`` write the files of the in-process run of the same seeds, with a worker killed
mid-study too; Ctrl-C cancels the cluster's work; the refusals of the options.

The files compared: the CSV and the PNG byte for byte, the JSON with every key equal but
``seconds`` (the wall time of the run).
"""

from dataclasses import dataclass
import json
import os
from pathlib import Path
import re
import signal
import socket
import subprocess
import time

import pytest
from suite_groups import DASK_CLUSTER
import yaml

from parafoil_sim.dispersion import landing_dispersion
from parafoil_sim.loads import design_loads
from parafoil_sim.model.geodesy import LocalTangentPlane

pytestmark = DASK_CLUSTER

#: The longest wait for a process of the cluster or a tool to reach a state, s.
WAIT_S = 120.0
RELEASE = (47.397742, 8.545594)
#: A small landing study: 150 m up, scattered wind, release point and heading; 8 draws.
LANDING_STUDY = {
    'samples': 8,
    'seed': 11,
    'sensor_noise': True,
    'telemetry': {
        'deploy_latitude_deg': RELEASE[0],
        'deploy_longitude_deg': RELEASE[1],
        'wind_east_mps': 2.0,
        'wind_north_mps': 1.0,
        'target_latitude_deg': LocalTangentPlane(*RELEASE).geodetic_deg(100.0, 80.0, 0.0)[0],
        'target_longitude_deg': LocalTangentPlane(*RELEASE).geodetic_deg(100.0, 80.0, 0.0)[1],
    },
    'scatter': {
        'wind_scale': {'uniform': [0.5, 1.5]},
        'wind_rotation_deg': {'normal': [0.0, 30.0]},
        'release_east_error_m': {'normal': [0.0, 40.0]},
        'heading_error_deg': {'uniform': [-180.0, 180.0]},
    },
    'inputs': {'load_mass_kg': {'normal': [200.0, 10.0]}},
    'fixed': {'deploy_altitude_m': 150.0},
}
#: A small design-load study: two inputs, 1500 drops, three outputs (one of the glide).
LOADS_STUDY = {
    'samples': 1500,
    'seed': 4,
    'inputs': {
        'load_mass_kg': {'normal': [200.0, 10.0]},
        'deploy_altitude_m': {'uniform': [600.0, 1500.0]},
    },
}
LOADS_OUTPUTS = 'peak_force_n,peak_time_s,altitude_loss_to_glide_m'


def wait_for(condition, what: str, timeout_s: float = WAIT_S):
    """Poll ``condition()`` until it is truthy; fail naming ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f'timed out waiting for {what}')


@dataclass
class Cluster:
    """A scheduler and its workers, started from the venv for this module."""

    address: str
    scheduler: subprocess.Popen
    workers: list
    client: object  # the test's own distributed.Client, to watch the scheduler

    def worker_addresses(self) -> list:
        return sorted(self.client.scheduler_info()['workers'])


def start(command: list, log: Path) -> subprocess.Popen:
    stream = open(log, 'wb')
    return subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT)


@pytest.fixture(scope='module')
def cluster(venv_bin, tmp_path_factory):
    from distributed import Client

    folder = tmp_path_factory.mktemp('dask')
    dask = os.path.join(venv_bin, 'dask')
    file = folder / 'scheduler.json'
    # port 0: the system chooses a free port, and the scheduler file says which
    scheduler = start(
        [dask, 'scheduler', '--host', '127.0.0.1', '--port', '0', '--no-dashboard',
         '--scheduler-file', str(file)],
        folder / 'scheduler.log',
    )  # fmt: skip

    def address():
        assert scheduler.poll() is None, (folder / 'scheduler.log').read_text()
        try:
            return json.loads(file.read_text())['address']
        except (OSError, ValueError, KeyError):
            return None

    where = wait_for(address, 'the scheduler file')
    workers = [
        start(
            [
                dask,
                'worker',
                where,
                '--nthreads',
                '1',
                '--no-nanny',
                '--no-dashboard',
                '--host',
                '127.0.0.1',
                '--name',
                f'w{k}',
            ],
            folder / f'worker{k}.log',
        )  # fmt: skip
        for k in range(2)
    ]
    client = Client(where, timeout='30s')
    client.wait_for_workers(2, timeout=WAIT_S)
    yield Cluster(where, scheduler, workers, client)
    client.close()
    for process in (*workers, scheduler):  # throwaway processes: no graceful close to wait for
        process.kill()
        process.wait()


def write_study(folder: Path, document: dict) -> Path:
    path = folder / 'study.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


@pytest.fixture(scope='module')
def landing_config(tmp_path_factory):
    return write_study(tmp_path_factory.mktemp('landing'), LANDING_STUDY)


@pytest.fixture(scope='module')
def loads_config(tmp_path_factory):
    return write_study(tmp_path_factory.mktemp('loads'), LOADS_STUDY)


@pytest.fixture(scope='module')
def landing_in_process(landing_config):
    out = landing_config.parent / 'in_process'
    status = landing_dispersion.main(
        ['--config', str(landing_config), '--out', str(out), '--no-progress']
    )
    assert status == 0
    return out


def tool(venv_bin: str, name: str, *args: str) -> list:
    return [os.path.join(venv_bin, name), *args, '--no-progress']


def landing_on(cluster: Cluster, venv_bin: str, config: Path, out: Path, chunk: str) -> list:
    """The command of the landing study on ``cluster`` in chunks of ``chunk`` draws."""
    return tool(venv_bin, 'landing_dispersion', '--config', str(config), '--out', str(out),
                '--scheduler', cluster.address, '--chunk-size', chunk)  # fmt: skip


def assert_same_results(out: Path, reference: Path, document: str) -> None:
    """Every file of ``reference`` in ``out``, the same bytes; the JSON the same but seconds."""
    names = sorted(p.name for p in reference.iterdir())
    assert sorted(p.name for p in out.iterdir()) == names
    for name in names:
        if name == document:
            continue
        assert (out / name).read_bytes() == (reference / name).read_bytes(), name
    ours = json.loads((out / document).read_text(encoding='utf-8'))
    theirs = json.loads((reference / document).read_text(encoding='utf-8'))
    for record in (ours, theirs):
        for value in (record, *record.values()):
            if isinstance(value, dict):
                value.pop('seconds', None)
    assert ours == theirs


def test_landing_dispersion_on_the_cluster_writes_the_in_process_files(
    cluster, landing_config, landing_in_process, tmp_path
):
    """Chunks of 3 draws (3 tasks, the last of 2) on two workers: the same files. The tool
    runs in this process (the installed executable in the tests below)."""
    out = tmp_path / 'cluster'
    args = ['--config', str(landing_config), '--out', str(out), '--no-progress']
    assert (
        landing_dispersion.main([*args, '--scheduler', cluster.address, '--chunk-size', '3']) == 0
    )
    assert_same_results(out, landing_in_process, 'landings.json')


def test_design_loads_on_the_cluster_writes_the_in_process_files(cluster, loads_config, tmp_path):
    """Chunks of 400 drops (4 tasks) on two workers against one chunk in this process."""
    reference = tmp_path / 'in_process'
    args = ('--config', str(loads_config), '--output', LOADS_OUTPUTS, '--no-progress')
    assert design_loads.main([*args, '--out', str(reference)]) == 0
    out = tmp_path / 'cluster'
    on_cluster = ['--scheduler', cluster.address, '--chunk-size', '400']
    assert design_loads.main([*args, '--out', str(out), *on_cluster]) == 0
    assert_same_results(out, reference, 'loads.json')


def processing(cluster: Cluster) -> dict:
    """The tasks each worker is running, by worker address."""
    return {worker: tasks for worker, tasks in cluster.client.processing().items() if tasks}


def test_ctrl_c_cancels_the_cluster_work_and_writes_nothing(
    cluster, venv_bin, landing_config, tmp_path
):
    out = tmp_path / 'interrupted'
    command = landing_on(cluster, venv_bin, landing_config, out, '1')
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell's foreground job
        # SIGINT as a terminal delivers it: a test run started in the background passes it
        # ignored to its children (see test_sobol_study)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    wait_for(lambda: processing(cluster), 'a draw of the study running on the cluster')
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground group
    stdout, stderr = process.communicate(timeout=WAIT_S)
    assert process.returncode == 130, stderr
    assert stderr.strip() == 'landing_dispersion: interrupted; nothing written', stderr
    assert not out.exists()
    # the study's tasks are cancelled: no worker runs one, none waits (8 draws of 1 each)
    wait_for(lambda: not processing(cluster), 'the cancelled draws to leave the workers')
    wait_for(lambda: not scheduler_tasks(cluster), 'the scheduler to forget the study')


def scheduler_tasks(cluster: Cluster) -> int:
    """How many tasks the scheduler holds (the test's own client holds none)."""
    return cluster.client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))


def test_a_worker_killed_mid_study_the_study_completes_with_the_same_files(
    cluster, venv_bin, landing_config, landing_in_process, tmp_path
):
    """The last test of the module: one worker is left after it."""
    out = tmp_path / 'killed'
    command = landing_on(cluster, venv_bin, landing_config, out, '1')
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim = cluster.worker_addresses()[0]
    wait_for(lambda: victim in processing(cluster), f'a draw running on worker {victim}')
    name = cluster.client.scheduler_info()['workers'][victim]['name']  # w0 or w1
    index = int(name[1:])
    cluster.workers[index].kill()  # SIGKILL: the worker's draws in flight are lost
    cluster.workers[index].wait()
    wait_for(lambda: victim not in cluster.worker_addresses(), 'the scheduler to lose the worker')
    stdout, stderr = process.communicate(timeout=WAIT_S)
    assert process.returncode == 0, stderr
    assert_same_results(out, landing_in_process, 'landings.json')


def test_a_chunk_that_kills_its_worker_ends_the_study_in_one_line(capsys):
    """KilledWorker (here at the first death: no failure allowed): exit 1, one line."""
    import dask

    from parafoil_sim.cli import run_tool
    from parafoil_sim.cli_studies import RunPlace, StudyRunner

    def study(_args) -> int:
        with StudyRunner(RunPlace(local_workers=1, chunk_size=2)) as runner:
            runner.map(lambda *_: os._exit(3), (), (list(range(4)),), 4)
        return 0

    with dask.config.set({'distributed.scheduler.allowed-failures': 0}):
        assert run_tool('landing_dispersion', study, None) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    # either chunk may be the first to have lost its worker
    assert re.fullmatch(
        r'landing_dispersion: failed: the chunk of draws (0 to 1|2 to 3) lost its worker process'
        r' .*\(KilledWorker: .*\); nothing written',
        err[0],
    ), err[0]


# ------------------------------------------------------------------------------ refusals
def free_port() -> int:
    """A port nothing listens on (bound and closed here)."""
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


REFUSALS = [
    (['--scheduler', 'tcp://127.0.0.1:{port}'], 'no scheduler there'),
    (['--cluster', 'local:0'], '--cluster local:0: N from 1 to'),
    (['--cluster', 'remote:3'], "--cluster 'remote:3': expected local:N"),
    (['--cluster', 'local:two'], "--cluster 'local:two': expected local:N"),
    (['--scheduler', 'tcp://127.0.0.1:8786', '--cluster', 'local:2'], 'give one'),
    (['--chunk-size', '0', '--cluster', 'local:2'], '--chunk-size 0 must be >= 1'),
]


@pytest.mark.parametrize('program', ['landing_dispersion', 'design_loads'])
@pytest.mark.parametrize(('options', 'named'), REFUSALS, ids=lambda v: str(v)[:30])
def test_a_bad_place_to_run_is_refused_in_one_line(
    program, options, named, landing_config, loads_config, tmp_path, capsys
):
    module = {'landing_dispersion': landing_dispersion, 'design_loads': design_loads}[program]
    config = landing_config if program == 'landing_dispersion' else loads_config
    options = [o.format(port=free_port()) for o in options]
    out = tmp_path / 'out'
    before = sorted(tmp_path.iterdir())
    assert module.main(['--config', str(config), '--out', str(out), *options]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and named in err, err
    assert err.startswith(f'{program}: error: ')
    assert sorted(tmp_path.iterdir()) == before and not out.exists()


def test_jobs_and_a_cluster_together_are_refused(landing_config, tmp_path, capsys):
    out = tmp_path / 'out'
    args = ['--config', str(landing_config), '--out', str(out), '--jobs', '2']
    assert landing_dispersion.main([*args, '--cluster', 'local:2']) == 2
    assert '--cluster and --jobs: give one' in capsys.readouterr().err
    assert not out.exists()
