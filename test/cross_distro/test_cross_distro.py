"""A Kilted node driven by the Jazzy client; a Jazzy node recorded by the Kilted recorder.

Fast DDS 2.14 (Jazzy) and 3.2 (Kilted) on localhost, one domain. Every wait is for a
condition (a reply, a log line, a process exit), bounded; counts are compared between the
two receivers of one publication (the client and the recorder), not against the clock.
"""

from pathlib import Path
import re
import signal
import subprocess
import time
from typing import Iterator

from mcap.reader import make_reader
import pytest

NS = '/cross'
NODE = f'{NS}/parafoil_opening'
REPLY = 'deployed: peak opening force 8655.0 N at 0.364 s; t_f1 1.093 s; t_f2 1.486 s'
ENDED = re.compile(r'drop ended: idle; largest opening force seen ([0-9.]+) N in (\d+) messages')
NODE_ENDED = re.compile(r'drop ended \(idle\) at t = [0-9.]+ s; largest opening force ([0-9.]+) N')


class Process:
    """An executable of one venv, output to a file, always stopped."""

    def __init__(self, exe: Path, args: list[str], env: dict, log: Path) -> None:
        self.log_path = log
        with open(log, 'wb') as out:
            self.popen = subprocess.Popen(
                [str(exe), *args], env=env, stdout=out, stderr=subprocess.STDOUT, cwd=log.parent
            )

    def log(self) -> str:
        return self.log_path.read_text(errors='replace')

    def wait_for(self, done, timeout_s: float) -> bool:
        """Until ``done(log)`` (the process's own progress) or it exits, bounded."""
        deadline = time.monotonic() + timeout_s
        while not done(self.log()):
            if self.popen.poll() is not None or time.monotonic() > deadline:
                return done(self.log())
            try:
                self.popen.wait(timeout=0.05)
            except subprocess.TimeoutExpired:
                pass
        return True

    def stop(self, sig: int = signal.SIGINT) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
            try:
                return self.popen.wait(timeout=15.0)
            except subprocess.TimeoutExpired:
                self.popen.kill()
        return self.popen.wait(timeout=5.0)


@pytest.fixture
def started(tmp_path) -> Iterator[list]:
    processes: list[Process] = []
    yield processes
    for process in processes:
        process.stop(signal.SIGKILL)


def node(bin_dir: Path, env: dict, tmp_path: Path, started: list) -> Process:
    process = Process(
        bin_dir / 'opening_node',
        ['--ros-args', '-r', f'__ns:={NS}', '-p', 'real_time_factor:=5.0'],
        env,
        tmp_path / f'node_{bin_dir.parent.name}.log',
    )
    started.append(process)
    assert process.wait_for(lambda log: 'ready' in log, 20.0), process.log()
    return process


def deploy_wait(bin_dir: Path, env: dict, tmp_path: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(bin_dir / 'deploy'), '--node', NODE, '--wait', '--timeout-s', '20'],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )


def test_kilted_node_driven_by_jazzy_deploy_wait(
    jazzy_bin, kilted_bin, bare_env, tmp_path, started
):
    kilted = node(kilted_bin, bare_env, tmp_path, started)
    done = deploy_wait(jazzy_bin, bare_env, tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == REPLY
    match = ENDED.search(lines[-1])
    assert match, done.stdout
    # the client saw the largest force the node published (the node logs it at the end); the
    # ticks sample the force, so that is at most the model's peak, and near it only when a
    # tick falls near 0.364 s (a loaded machine shifts the ticks: 8355 N was seen)
    assert kilted.wait_for(lambda log: NODE_ENDED.search(log) is not None, 10.0), kilted.log()
    published = float(NODE_ENDED.search(kilted.log()).group(1))
    assert float(match.group(1)) == published
    assert 0.9 * 8655.0 < published <= 8655.05
    assert kilted.stop() == 0, kilted.log()
    assert 'Traceback' not in kilted.log()


def test_jazzy_node_recorded_by_kilted_recorder(
    jazzy_bin, kilted_bin, bare_env, tmp_path, started
):
    jazzy = node(jazzy_bin, bare_env, tmp_path, started)
    out = tmp_path / 'logs'
    out.mkdir()
    recorder = Process(
        kilted_bin / 'recorder',
        ['--ros-args', '-r', f'__ns:={NS}', '-p', f'output_dir:={out}'],
        bare_env,
        tmp_path / 'recorder.log',
    )
    started.append(recorder)
    # ready: every topic the recorder records matched, the latched phase in (docs/recorder.md)
    assert recorder.wait_for(
        lambda log: any(line.startswith('ready:') for line in log.splitlines()), 30.0
    ), recorder.log()
    done = deploy_wait(jazzy_bin, bare_env, tmp_path)
    assert done.returncode == 0, done.stderr
    received = int(ENDED.search(done.stdout.splitlines()[-1]).group(2))
    assert recorder.stop(signal.SIGINT) == 0, recorder.log()
    assert jazzy.stop() == 0 and 'Traceback' not in jazzy.log() + recorder.log()
    (path,) = out.glob('*.mcap')
    counts: dict[str, int] = {}
    phases = []
    with open(path, 'rb') as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == f'{NS}/phase':
                phases.append(message.data[8:].rstrip(b'\0').decode())
    # The client and the recorder received the same publication: the same number of ticks.
    assert counts[f'{NS}/opening_force'] == received
    for topic in ('velocity', 'trajectory_angle', 'odometry'):
        assert counts[f'{NS}/{topic}'] == received, topic
    assert phases[-4:] == ['initial_inflation', 'filling', 'gliding', 'idle']
