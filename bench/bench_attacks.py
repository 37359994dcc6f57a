"""Attack counts: bad input to every executable, refused cleanly or not. Not a test.

Runs issue 22's attacks (and their neighbours) against the installed executables, with an
opening_node and a recorder running in one namespace: bad node names, timeouts, values and
files to ``deploy``, ``simulate_opening``, ``sobol_study``, ``design_loads`` and
``opening_node``; SIGINT and SIGTERM while ``deploy`` waits and during the node's start; 16
concurrent ``deploy`` commands (clean when the node holds the accepted command's values);
``deploy --abort --timeout-s 2`` against the running node (clean when it finds the node).
An attack is refused cleanly when its exit status is the one expected, stderr has at most
two lines (argparse's usage and one) and no traceback. It prints one line per attack that
was not clean, then the counts: tried, refused cleanly, tracebacks.

Run: ``.venv/bin/python bench/bench_attacks.py [--bin DIR] [--json FILE]`` (``--bin``: the
folder of the executables to attack, default this interpreter's).
"""

import argparse
import json
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

NS = f'/attack{os.getpid()}'
NODE = f'{NS}/parafoil_opening'
BINARY = bytes(random.Random(22).getrandbits(8) for _ in range(4096))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bin', default=os.path.dirname(sys.executable))
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 232)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    work = Path(tempfile.mkdtemp(prefix='attacks_'))
    files = make_files(work)
    log = open(work / 'node.log', 'w')
    ros = ['--ros-args', '-r', f'__ns:={NS}']
    node = subprocess.Popen([f'{args.bin}/opening_node', *ros], stdout=log, stderr=log)
    recorder = subprocess.Popen(
        [f'{args.bin}/recorder', *ros, '-p', f'output_dir:={work}'], stdout=log, stderr=log
    )
    results = []
    try:
        wait_for_line(work / 'node.log', 'ready: call deploy')
        for program, argv, expected in command_attacks(files):
            results.append(attack(args.bin, program, argv, expected, work))
        results += signal_attacks(args.bin, work)
        results += concurrent_deploys(args.bin)
        results += abort_discovery(args.bin)
    finally:
        for process in (recorder, node):
            process.send_signal(signal.SIGINT)
            process.wait(timeout=30)
    unclean = [r for r in results if not r['clean']]
    for r in unclean:
        print(f'NOT CLEAN: {r["what"]}: exit {r["status"]}: {r["stderr"][:300]!r}')
    tracebacks = sum(r['traceback'] for r in results)
    print(
        f'tried {len(results)}, refused cleanly {len(results) - len(unclean)},'
        f' tracebacks {tracebacks}'
    )
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2) + '\n')
    return 0


def make_files(work: Path) -> dict:
    files = {
        'binary': work / 'random.bin',
        'bad_yaml': work / 'bad.yaml',
        'sobol_glide': work / 'sobol_glide.yaml',
        'loads_glide': work / 'loads_glide.yaml',
        'typo_params': work / 'typo.yaml',
    }
    files['binary'].write_bytes(BINARY)
    files['bad_yaml'].write_text('inputs:\n  load_mass_kg: [1, 2\n  other: {\n')
    files['sobol_glide'].write_text(
        'inputs:\n  load_mass_kg: {lower: 150.0, upper: 250.0}\nglide_duration_s: 0\n'
    )
    files['loads_glide'].write_text(
        'inputs:\n  load_mass_kg: {uniform: [150.0, 250.0]}\nglide_duration_s: 0\n'
    )
    files['typo_params'].write_text(
        '/**/parafoil_opening:\n  ros__parameters:\n    load_mas_kg: 250.0\n'
    )
    return {k: str(v) for k, v in files.items()}


def command_attacks(f: dict) -> list:
    deploy = [
        ['--node', name]
        for name in ('/para-foil/parafoil_opening', '/a b/c', '/1abc/x', '', '/', '//', '~x')
    ]
    deploy += [['--timeout-s', t] for t in ('inf', '-inf', 'nan', '1e300', '1e10', '0', '-1', '')]
    deploy += [
        ['--node', NODE, '--load-mass-kg', v] for v in ('', 'nan', 'inf', '-1', '1e300', 'x')
    ]
    deploy += [['--node', NODE, '--bogus'], ['--node', NODE, '--abort', '--wait']]
    attacks = [('deploy', a, {2}) for a in deploy]
    attacks.append(('deploy', ['--node', f'{NS}/recorder', '--load-mass-kg', '150'], {2}))
    attacks.append(('deploy', ['--node', '/nobody/parafoil_opening', '--timeout-s', '1'], {3}))
    sim = [
        ['--conditions', f['binary']],
        ['--conditions', f['bad_yaml']],
        ['--conditions', '/no/such/file.yaml'],
        *(['--glide-duration-s', g] for g in ('0', '1e9', '-1', 'nan', 'inf', '')),
        ['--load-mass-kg', repr(50.00000000000001 * 60.0)],
        ['--no-such-option'],
    ]
    attacks += [('simulate_opening', a, {2}) for a in sim]
    sobol = [
        ['--config', f['binary']],
        ['--config', f['bad_yaml']],
        ['--config', f['sobol_glide']],
        ['--samples', '1073741824'],
        ['--samples', str(2**40)],
        ['--samples', 'many'],
        ['--convergence', f'512,{2**40}'],
    ]
    attacks += [('sobol_study', a, {2}) for a in sobol]
    loads = [
        ['--config', f['binary']],
        ['--config', f['bad_yaml']],
        ['--config', f['loads_glide']],
        ['--samples', '1000000000000000'],
        ['--bogus'],
    ]
    attacks += [('design_loads', a, {2}) for a in loads]
    node = [
        ['--ros-args', '-r', '__ns:=/typo', '-p', 'load_mas_kg:=250'],
        ['--ros-args', '-r', '__ns:=/typo', '--params-file', f['typo_params']],
        ['--ros-args', '-r', '__ns:=/typo', '-p', 'load_mass_kg:=nan'],
        ['--ros-args', '-r', '__ns:=/typo', '-p', 'glide_duration_s:=0.0'],
    ]
    attacks += [('opening_node', a, {2}) for a in node]
    return attacks


def attack(bin_dir, program, argv, expected, work, what=None) -> dict:
    """Run one command; one that has not ended after 60 s is killed and counts as not clean."""
    try:
        done = subprocess.run(
            [f'{bin_dir}/{program}', *argv], capture_output=True, text=True, timeout=60, cwd=work
        )
    except subprocess.TimeoutExpired as hung:
        stderr = hung.stderr.decode(errors='replace') if hung.stderr else ''
        return verdict(what or f'{program} {argv}', 'hung 60 s', stderr, expected)
    return verdict(what or f'{program} {argv}', done.returncode, done.stderr, expected)


def verdict(what, status, stderr, expected) -> dict:
    traceback = 'Traceback' in stderr
    clean = status in expected and not traceback and len(stderr.splitlines()) <= 2
    return {
        'what': what,
        'status': status,
        'clean': clean,
        'traceback': traceback,
        'stderr': stderr,
    }


def signal_attacks(bin_dir, work) -> list:
    import rclpy

    results = []
    rclpy.init()
    watcher = rclpy.create_node(f'attack_watcher_{os.getpid()}')
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            command = subprocess.Popen(
                [f'{bin_dir}/deploy', '--node', '/nobody/x', '--timeout-s', '60'],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            on_graph(watcher, f'deploy_client_{command.pid}', None)
            command.send_signal(sig)
            _, err = command.communicate(timeout=30)
            results.append(verdict(f'deploy waiting, {sig.name}', command.returncode, err, {130}))
        for sig in (signal.SIGTERM, signal.SIGINT):
            ns = f'/starting{sig.value}'
            out = open(work / f'start{sig.value}.log', 'w+')
            start = subprocess.Popen(
                [f'{bin_dir}/opening_node', '--ros-args', '-r', f'__ns:={ns}'],
                stdout=out,
                stderr=out,
            )
            on_graph(watcher, 'parafoil_opening', ns)
            sent = time.monotonic()
            start.send_signal(sig)
            start.wait(timeout=60)
            elapsed = time.monotonic() - sent
            out.seek(0)
            text = out.read()
            r = verdict(f'opening_node starting, {sig.name}', start.returncode, '', {0})
            r['elapsed_s'] = elapsed
            r['clean'] = r['clean'] and 'ready:' not in text and elapsed < 2.5
            r['stderr'] = f'{elapsed:.2f} s to exit; ready logged: {"ready:" in text}'
            results.append(r)
    finally:
        watcher.destroy_node()
        rclpy.shutdown()
    return results


def on_graph(watcher, name, namespace, timeout_s=60.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for n, ns in watcher.get_node_names_and_namespaces():
            if n == name and (namespace is None or ns == namespace):
                return
        time.sleep(0.02)  # the graph is updated by the middleware's threads
    raise SystemExit(f'{name} never joined the graph')


def concurrent_deploys(bin_dir, runs: int = 3) -> list:
    results = []
    for run in range(runs):
        masses = [200 + i for i in range(1, 17)]
        commands = [
            subprocess.Popen(
                [f'{bin_dir}/deploy', '--node', NODE, '--load-mass-kg', str(m)]
                + ['--real-time-factor', '0.05', '--timeout-s', '60'],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for m in masses
        ]
        for c in commands:
            try:
                c.communicate(timeout=180)
            except subprocess.TimeoutExpired:  # counted below as not accepted
                c.kill()
                c.communicate()
        accepted = [m for m, c in zip(masses, commands, strict=True) if c.returncode == 0]
        held = get_load_mass(bin_dir)
        r = verdict(f'16 concurrent deploys, run {run}', 0, '', {0})
        r['clean'] = len(accepted) == 1 and held == float(accepted[0])
        r['stderr'] = f'accepted {accepted}, node holds load_mass_kg {held}'
        results.append(r)
        subprocess.run([f'{bin_dir}/deploy', '--node', NODE, '--abort'], capture_output=True)
    return results


def get_load_mass(bin_dir) -> float:
    code = (
        'import rclpy, sys\n'
        'from rcl_interfaces.srv import GetParameters\n'
        'rclpy.init(); n = rclpy.create_node("attack_reader")\n'
        f'c = n.create_client(GetParameters, "{NODE}/get_parameters")\n'
        'assert c.wait_for_service(timeout_sec=60)\n'
        'f = c.call_async(GetParameters.Request(names=["load_mass_kg"]))\n'
        'rclpy.spin_until_future_complete(n, f, timeout_sec=30)\n'
        'print(f.result().values[0].double_value)\n'
    )
    done = subprocess.run(
        [f'{bin_dir}/python', '-c', code], capture_output=True, text=True, timeout=120
    )
    return float(done.stdout.strip() or 'nan')


def abort_discovery(bin_dir, runs: int = 10) -> list:
    results = []
    for run in range(runs):
        done = subprocess.run(
            [f'{bin_dir}/deploy', '--node', NODE, '--abort', '--timeout-s', '2'],
            capture_output=True,
            text=True,
            timeout=60,
        )
        r = verdict(f'deploy --abort --timeout-s 2, run {run}', done.returncode, done.stderr, {1})
        r['clean'] = r['clean'] and 'no drop is active' in done.stderr
        results.append(r)
    return results


def wait_for_line(path: Path, text: str, timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while text not in path.read_text(errors='replace'):
        if time.monotonic() > end:
            raise SystemExit(f'no {text!r} in {path}')
        time.sleep(0.05)  # a poll of the log file


if __name__ == '__main__':
    sys.exit(main())
