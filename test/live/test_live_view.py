"""The installed live_view against the installed opening_node, read by independent clients.

One node, one live_view and one drop serve every test here. Connected before the deploy:
- client A, Foxglove's own protocol client and ROS 2 decoder in Node.js (test/live_client,
  @foxglove/ws-protocol and @foxglove/rosmsg2-serialization), subscribed to every channel;
- client B, the same client stuck: it subscribes, then never reads its socket again;
- a real browser (Debian's chromium, headless) showing test/live_client/page.html, the same
  protocol client bundled offline by esbuild, read through the DevTools protocol.
Client C connects mid-drop and D after it. What the node published is counted by the test's
own rclpy subscriber (the rclpy/C decoder, no code shared with the clients). No fixed sleeps:
every wait is on a condition, bounded. The Makefile installs the npm packages (npm ci), the
page's bundle and chromium before the suite (`make test`).
"""

from contextlib import contextmanager
import functools
import http.server
import json
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import threading
import time
from typing import Any, Callable, Iterator

from node_helpers import Graph, node_in, stamp_ns, start_deploy
from paths import REPO, TEST_DIR
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from suite_groups import ROS_GRAPH

from parafoil_sim import message_definitions, topics
from parafoil_sim.cli import ExitStatus, installed_config_path
from parafoil_sim.live.channels import live_topics
from parafoil_sim.live.server import websocket_url
from parafoil_sim.node.drop_settings import DropSettings

pytestmark = ROS_GRAPH

CLIENT_DIR = TEST_DIR / 'live_client'
NS = '/liveview'
NODE = f'{NS}/parafoil_opening'
RTF = 5.0
RATE_HZ = 100.0  # the node's default update_rate_hz
#: The node's own threshold for a rate that is kept (WARN below it, docs/node.md).
RATE_FRACTION = 0.95
SERVED = {f'{NS}/{t.name}' if not t.name.startswith('/') else t.name: t for t in topics.recorded()}
TICK_NAMES = [f'{NS}/{t.name}' for t in topics.TICK_TOPICS if t.recorded]
PHASE = f'{NS}/phase'
CHROMIUM_FLAGS = [
    '--headless',
    '--no-sandbox',
    '--disable-gpu',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
    '--no-first-run',
]


def wait_until(done: Callable[[], Any], timeout_s: float, what: str | Callable[[], str]) -> Any:
    end = time.monotonic() + timeout_s
    while True:
        value = done()
        if value:
            return value
        assert time.monotonic() < end, (
            f'timed out waiting for {what() if callable(what) else what}'
        )
        time.sleep(0.02)


class Process:
    """A child process with its stdout and stderr in files, killed at the end."""

    def __init__(self, name: str, cmd: list[str], directory: Path, **kwargs: Any) -> None:
        self.out = directory / f'{name}.out'
        self.err = directory / f'{name}.err'
        with open(self.out, 'wb') as out, open(self.err, 'wb') as err:
            self.proc = subprocess.Popen(
                cmd, stdout=out, stderr=err, stdin=subprocess.PIPE, **kwargs
            )

    def lines(self) -> list[str]:
        return self.out.read_text(errors='replace').splitlines()

    def stderr(self) -> str:
        return self.err.read_text(errors='replace')

    def line_starting(self, prefix: str) -> str | None:
        assert self.proc.poll() is None, f'{self.out.name} exited:\n{self.stderr()}'
        return next((line for line in self.lines() if line.startswith(prefix)), None)

    def send(self, text: str) -> None:
        self.proc.stdin.write(text.encode() + b'\n')
        self.proc.stdin.flush()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)


class JsClient(Process):
    """test/live_client/client.js: Foxglove's protocol client, decoding every message."""

    def __init__(self, name: str, url: str, directory: Path, stall: bool = False) -> None:
        cmd = ['node', str(CLIENT_DIR / 'client.js'), url] + (['--stall'] if stall else [])
        super().__init__(name, cmd, directory)

    def events(self, kind: str) -> list[dict]:
        events = [json.loads(line) for line in self.lines() if line.startswith('{')]
        return [e for e in events if e['event'] == kind]

    def wait_subscribed(self) -> dict:
        return wait_until(lambda: self.events('subscribed'), 20.0, 'the client to subscribe')[0]

    def summary(self, until: Callable[[dict], bool] = lambda _: True) -> dict:
        """Ask for summaries (a line 'report') until ``until`` holds; then stop the client."""
        end = time.monotonic() + 20.0
        while True:
            asked = len(self.events('summary'))
            self.send('report')
            wait_until(lambda n=asked: len(self.events('summary')) > n, 20.0, 'a summary')
            summary = self.events('summary')[-1]
            if until(summary) or time.monotonic() > end:
                break
        self.send('stop')
        self.proc.wait(timeout=20)
        return summary


def odometry_stamp_ns(data: bytes) -> int:
    """The stamp of a raw odometry message, ns."""
    message = deserialize_message(data, SERVED[f'{NS}/odometry'].message_class())
    return stamp_ns(message.header.stamp)


class Counter:
    """The test's own subscriber: every message of every served topic, decoded by rclpy."""

    def __init__(self) -> None:
        self.graph = Graph('live_view_test')
        self.received: dict[str, list[bytes]] = {name: [] for name in SERVED}
        for name, topic in SERVED.items():
            latched = topic.qos.transient_local
            qos = QoSProfile(
                depth=10 if latched else 1000,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL
                if latched
                else DurabilityPolicy.VOLATILE,
            )
            self.graph.node.create_subscription(
                topic.message_class(), name, self.received[name].append, qos, raw=True
            )

    def decoded(self, name: str) -> list[Any]:
        msg_class = SERVED[name].message_class()
        return [deserialize_message(data, msg_class) for data in self.received[name]]

    def phases(self) -> list[str]:
        return [m.data for m in self.decoded(PHASE)]

    def spin_until(self, done: Callable[[], bool], timeout_s: float, what: str) -> None:
        assert self.graph.spin_until(done, timeout_s), f'timed out waiting for {what}'


class PageServer:
    """test/live_client/ over HTTP on a free localhost port, in a thread."""

    def __init__(self) -> None:
        handler = functools.partial(Quiet, directory=str(CLIENT_DIR))
        self.httpd = http.server.ThreadingHTTPServer(('127.0.0.1', 0), handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def url(self, live_url: str) -> str:
        return f'http://127.0.0.1:{self.httpd.server_port}/page.html?url={live_url}'

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: Any) -> None:
        pass


class Browser:
    """Headless chromium on the page, and test/live_client/probe.js reading it (DevTools)."""

    def __init__(self, page_url: str, directory: Path) -> None:
        profile = directory / 'chromium-profile'  # a fresh --user-data-dir
        command = [
            shutil.which('chromium') or 'chromium',
            *CHROMIUM_FLAGS,
            f'--user-data-dir={profile}',
            '--remote-debugging-port=0',
            '--window-size=820,720',
            page_url,
        ]
        self.chromium = Process('chromium', command, directory)
        port_file = profile / 'DevToolsActivePort'
        wait_until(
            lambda: port_file.is_file() and port_file.read_text().count('\n') >= 1,
            30.0,
            'chromium to open its DevTools port',
        )
        self.probe = Process(
            'probe', ['node', str(CLIENT_DIR / 'probe.js'), str(port_file)], directory
        )

    def readings(self) -> list[dict]:
        return [json.loads(line) for line in self.probe.lines() if line.startswith('{')]

    def last(self) -> dict | None:
        shown = [r for r in self.readings() if 'status' in r]
        return shown[-1] if shown else None

    def screenshot(self, path: Path) -> None:
        count = sum(1 for r in self.readings() if r.get('event') == 'shot')
        self.probe.send(f'shot {path}')
        wait_until(
            lambda: sum(1 for r in self.readings() if r.get('event') == 'shot') > count,
            20.0,
            'the screenshot',
        )

    def close(self) -> None:
        if self.probe.proc.poll() is None:
            self.probe.send('stop')
            try:
                self.probe.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        self.probe.kill()
        if self.chromium.proc.poll() is None:
            self.chromium.proc.send_signal(signal.SIGTERM)
            try:
                self.chromium.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        self.chromium.kill()


def require_clients() -> None:
    missing = [
        p
        for p in (CLIENT_DIR / 'node_modules', CLIENT_DIR / 'dist' / 'page.bundle.js')
        if not p.exists()
    ]
    assert not missing, f'{missing} missing: `make test` installs them (npm ci, the page bundle)'
    assert shutil.which('node'), 'Node.js is not on PATH'
    assert shutil.which('chromium'), 'chromium is missing: `make test` installs it (apt-get)'


@contextmanager
def live_view_in(venv_bin: str, directory: Path, *params: str) -> Iterator[Process]:
    command = [os.path.join(venv_bin, 'live_view'), '--ros-args', '-r', f'__ns:={NS}']
    for param in params:
        command += ['-p', param]
    process = Process('live_view', command, directory)
    try:
        yield process
    finally:
        if process.proc.poll() is None:
            process.proc.send_signal(signal.SIGINT)
            try:
                process.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        process.kill()


@pytest.fixture(scope='module')
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp('live_view')


@pytest.fixture(scope='module')
def node(venv_bin, work):
    """The installed opening_node, publishing synchronously.

    In Fast DDS's default asynchronous mode a sender thread starved of CPU on a loaded machine
    lets the node's keep-last-10 writers overwrite samples before they leave the node, a loss
    upstream of every subscriber that would make the counts differ by what each subscriber
    was sent, not by what live_view forwarded (as test_recorder_node.py's publisher).
    """
    previous = os.environ.get('RMW_FASTRTPS_PUBLICATION_MODE')
    os.environ['RMW_FASTRTPS_PUBLICATION_MODE'] = 'SYNCHRONOUS'
    try:
        with node_in(venv_bin, work, NS, signal.SIGINT) as process:
            restore_env('RMW_FASTRTPS_PUBLICATION_MODE', previous)
            yield process
    finally:
        restore_env('RMW_FASTRTPS_PUBLICATION_MODE', previous)


def restore_env(name: str, value: str | None) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value


@pytest.fixture(scope='module')
def live(venv_bin, work, node):
    """The installed live_view on a free port (0), ready: every topic matched."""
    with live_view_in(venv_bin, work, 'port:=0') as process:
        wait_until(lambda: process.line_starting('ready:'), 30.0, "live_view's ready line")
        url = re.search(r'ws://[0-9.]+:[0-9]+', process.line_starting('serving:')).group(0)
        yield process, url
    assert process.proc.returncode == ExitStatus.OK, process.stderr()
    assert 'Traceback' not in process.stderr()


@pytest.fixture(scope='module')
def drop(venv_bin, live, work):
    """One validation drop at 5x real time watched by everything; what each one saw."""
    require_clients()
    _, url = live
    counter = Counter()
    page = PageServer()
    browser = Browser(page.url(url), work)
    clients = {'A': JsClient('client_a', url, work), 'B': JsClient('client_b', url, work, True)}
    try:
        # Everyone is connected, subscribed and has the latched phase before the deploy.
        counter.spin_until(lambda: counter.phases() == ['idle'], 20.0, "the test's subscriber")
        subscribed = {name: c.wait_subscribed() for name, c in clients.items()}
        wait_until(
            lambda: (browser.last() or {}).get('phase') == 'idle', 30.0, 'the page to connect'
        )
        deploy = start_deploy(venv_bin, '--node', NODE, '--real-time-factor', str(RTF))
        odometry = counter.received[f'{NS}/odometry']
        # Mid-drop: in the glide, well after the last change of phase before the end.
        counter.spin_until(
            lambda: 'gliding' in counter.phases() and len(odometry) >= 60, 20.0, 'the glide'
        )
        clients['C'] = JsClient('client_c', url, work)
        counter.spin_until(lambda: clients['C'].events('subscribed'), 20.0, 'client C')
        subscribed['C'] = clients['C'].events('subscribed')[0]
        screenshot = work / 'page.png'
        browser.screenshot(screenshot)
        counter.spin_until(lambda: counter.phases()[-1] in ('idle', 'aborted'), 30.0, 'the end')
        # The last tick's messages may arrive after the phase (one DDS reader each): wait for
        # the odometry of the drop's end (the node's defaults: t_f2 + the glide) and as many
        # messages on every tick topic. Equal counts alone held once two ticks short (Kilted).
        end_ns = odometry_stamp_ns(odometry[0]) + round(DropSettings().end_time_s * 1e9)
        counter.spin_until(
            lambda: (
                odometry_stamp_ns(odometry[-1]) == end_ns
                and {len(counter.received[name]) for name in TICK_NAMES} == {len(odometry)}
            ),
            10.0,
            "the last tick at the test's subscriber",
        )
        deploy.communicate(timeout=10)
        # The end of the drop has reached the page (reliable delivery may repair a sample late).
        total = len(odometry)
        wait_until(
            lambda: (browser.last() or {}).get('count') == total,
            20.0,
            lambda: f'the page to show {total} messages (it shows {browser.last()})',
        )
        clients['D'] = JsClient('client_d', url, work)  # connects after the drop
        subscribed['D'] = clients['D'].wait_subscribed()
        wait_until(lambda: clients['D'].events('phase'), 20.0, 'the latched phase at D')
        summaries = {name: clients[name].summary() for name in ('D', 'C', 'B')}
        # A has received everything (within a bounded wait: its queue is its own).
        summaries['A'] = clients['A'].summary(
            lambda s: all(s['counts'][name] >= total for name in TICK_NAMES)
        )
        yield {
            'counter': counter,
            'subscribed': subscribed,
            'summaries': summaries,
            'readings': browser.readings(),
            'last_reading': browser.last(),
            'screenshot': screenshot,
            'deploy_status': deploy.returncode,
        }
    finally:
        for client in clients.values():
            client.kill()
        browser.close()
        page.close()
        counter.graph.close()


def test_channels_are_the_recorder_topics_with_the_mcap_schemas():
    served = live_topics(topics.recorded_names(), topics.recorded_types(), ['phase'])
    assert [t.name for t in served][-1] == 'phase'  # latched last (see live_topics)
    assert {t.name for t in served} == set(topics.recorded_names())
    for topic in served:
        assert topic.schema == message_definitions.message_definition(topic.type_name)
        assert topic.latched == (topic.name == 'phase')


@pytest.mark.parametrize(
    ('names', 'types', 'latched', 'fragment'),
    [
        ([], [], [], 'empty'),
        (['a', 'b'], ['std_msgs/msg/Float64'], [], 'same length'),
        (['a'], ['std_msgs/msg/Float64'], ['b'], "'transient_local_topics': b"),
        (['a'], ['std_msgs/msg/NoSuchType'], [], 'NoSuchType'),
    ],
)
def test_bad_topic_lists_are_refused_by_name(names, types, latched, fragment):
    with pytest.raises(ValueError, match=fragment):
        live_topics(names, types, latched)


def test_every_channel_is_offered_with_its_ros2_schema(drop):
    for name in ('A', 'B', 'C', 'D'):
        channels = {c['topic']: c['schemaName'] for c in drop['subscribed'][name]['channels']}
        assert channels == {topic: t.type_name for topic, t in SERVED.items()}, name


def test_client_receives_and_decodes_every_message_the_node_published(drop):
    counter, a = drop['counter'], drop['summaries']['A']
    assert drop['deploy_status'] == 0
    assert not any(a['failures'].values()), a['failures']
    published = {name: len(counter.received[name]) for name in TICK_NAMES}
    assert len(set(published.values())) == 1 and published[f'{NS}/odometry'] > 100, published
    assert {name: a['counts'][name] for name in TICK_NAMES} == published
    # Foxglove's decoder and rclpy's agree on the values (the same CDR bytes, two decoders).
    forces = [m.data for m in counter.decoded(f'{NS}/opening_force')]
    assert a['largestForce'] == max(forces)
    assert a['phases'] == counter.phases()  # the latched idle first, then every change
    assert a['phases'][0] == 'idle' and a['phases'][-1] == 'idle'
    assert a['counts']['/diagnostics'] >= 1


def test_a_client_that_never_reads_does_not_hold_back_the_other_or_the_node(drop):
    counter, a, b = drop['counter'], drop['summaries']['A'], drop['summaries']['B']
    odometry = counter.received[f'{NS}/odometry']
    # The stuck client read nothing after it subscribed (at most the latched phase).
    assert sum(b['counts'][name] for name in TICK_NAMES) == 0, b['counts']
    # The other one still received every message (the test above, for this drop).
    assert a['counts'][f'{NS}/odometry'] == len(odometry)
    # The node kept its rate: the drop's wall time is its simulated time / RTF (the node's
    # clock follows the wall), so it ticked rate x that, and its own status never warned.
    stamps = [
        m.header.stamp.sec * 1e9 + m.header.stamp.nanosec
        for m in counter.decoded(f'{NS}/odometry')
    ]
    wall_s = (stamps[-1] - stamps[0]) * 1e-9 / RTF
    assert len(odometry) - 1 >= RATE_FRACTION * RATE_HZ * wall_s, (len(odometry), wall_s)
    levels = [
        status.level for message in counter.decoded('/diagnostics') for status in message.status
    ]
    assert levels and all(level in (0, b'\x00') for level in levels), levels


def test_a_client_connecting_mid_drop_gets_the_channels_the_phase_and_the_data(drop):
    a, c = drop['summaries']['A'], drop['summaries']['C']
    assert not any(c['failures'].values())
    assert c['phases'][0] in ('initial_inflation', 'filling', 'gliding'), c['phases']
    assert c['phases'][-1] == 'idle'
    assert c['phases'] == a['phases'][a['phases'].index(c['phases'][0]) :]
    for name in TICK_NAMES:
        assert 0 < c['counts'][name] < a['counts'][name], (name, c['counts'])


def test_the_latched_phase_goes_to_each_new_subscriber_only(drop):
    a, d = drop['summaries']['A'], drop['summaries']['D']
    assert d['phases'] == ['idle']
    assert sum(d['counts'][name] for name in TICK_NAMES) == 0
    # A (connected all along) did not receive D's copy of the phase.
    assert a['phases'] == drop['counter'].phases()


def test_the_browser_page_shows_the_live_opening_force(drop):
    counter = drop['counter']
    forces = [m.data for m in counter.decoded(f'{NS}/opening_force')]
    shown = [r for r in drop['readings'] if r.get('count')]
    # Live: the page showed the force while the drop ran, not only at its end.
    assert any(0 < r['count'] < len(forces) for r in shown), shown[-3:]
    for reading in shown:  # what it shows is the force of that message
        assert reading['force'] == forces[reading['count'] - 1]
    last = drop['last_reading']
    assert last['count'] == len(forces)
    assert last['peak'] == max(forces)
    assert last['shownPeak'] == f'{max(forces):.1f}'
    assert drop['screenshot'].read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def layout_paths(layout: dict) -> list[str]:
    """Every message path of a Foxglove layout: panels' paths, x-axis paths, map topics."""
    found = []

    def walk(value: Any, key: str = '') -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, k)
        elif isinstance(value, list):
            for v in value:
                walk(v, key)
        elif (
            isinstance(value, str)
            and value.startswith('/')
            and key
            in (
                'value',
                'followTopic',
            )
        ):
            found.append(value)

    walk(layout['configById'])
    return found


def test_the_foxglove_layout_finds_every_path_in_the_live_data(drop):
    """config/foxglove_layout.json (for namespace /parafoil) against the live channels."""
    layout = json.loads(installed_config_path('foxglove_layout.json').read_text())
    first = drop['summaries']['A']['first']
    paths = layout_paths(layout)
    assert len(paths) >= 8, paths
    for path in paths:
        assert path.startswith('/parafoil/'), path
        live_path = NS + path[len('/parafoil') :]
        topic = next((t for t in first if live_path == t or live_path.startswith(t + '.')), None)
        assert topic is not None, f'{path}: no live channel'
        value = first[topic]
        for field in live_path[len(topic) + 1 :].split('.') if live_path != topic else []:
            assert isinstance(value, dict) and field in value, f'{path}: no field {field!r}'
            value = value[field]


def test_a_port_in_use_is_one_line_and_exit_2(venv_bin, live):
    _, url = live
    port = url.rsplit(':', 1)[1]
    result = subprocess.run(
        [os.path.join(venv_bin, 'live_view'), '--ros-args', '-p', f'port:={port}'],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == ExitStatus.BAD_INPUT
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'in use' in lines[0] and port in lines[0], result.stderr


@pytest.mark.parametrize(
    ('params', 'fragment'),
    [
        (['topics:=[]'], "parameter 'topics' is empty"),
        (['types:=[]'], "'types' (0 entries)"),
        (['topics:=[]', 'types:=[]'], "parameter 'topics' is empty"),
        (['transient_local_topics:=[]', 'topics:=[]'], "parameter 'topics' is empty"),
    ],
    ids=['topics', 'types', 'both', 'latched-and-topics'],
)
def test_an_empty_topic_list_is_one_line_and_exit_2(venv_bin, tmp_path, params, fragment):
    """Issue 28: ``types:=[]`` was a ParameterUninitializedException traceback, exit 1."""
    args = [a for p in params for a in ('-p', p)]
    result = subprocess.run(
        [os.path.join(venv_bin, 'live_view'), '--ros-args', '-p', 'port:=0', *args],
        capture_output=True, text=True, timeout=60, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == ExitStatus.BAD_INPUT, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr
    assert lines[0].startswith('live_view: ')


def test_an_ipv6_host_is_printed_in_brackets(venv_bin, tmp_path):
    """Issue 28: ``host:=::1`` printed ``ws://::1:8765``, which no client can parse."""
    process = Process(
        'ipv6',
        [os.path.join(venv_bin, 'live_view'), '--ros-args', '-p', 'host:=::1', '-p', 'port:=0'],
        tmp_path,
    )
    try:
        line = wait_until(lambda: process.line_starting('serving:'), 60.0, 'the serving line')
    finally:
        process.proc.send_signal(signal.SIGINT)
        status = process.proc.wait(timeout=20)
    assert re.match(r'serving: ws://\[::1\]:\d+ \(', line), line
    assert status == 0 and 'Traceback' not in process.stderr(), process.stderr()


def test_the_docs_give_the_channel_count_of_the_one_topic_list():
    """docs/live_view.md said 10 channels where 15 are served (issue 28)."""
    text = (REPO / 'docs' / 'live_view.md').read_text(encoding='utf-8')
    counts = [int(n) for n in re.findall(r'\((\d+) channels', text)]
    assert counts, 'docs/live_view.md gives no channel count'
    assert set(counts) == {len(topics.recorded_names())}, counts


@pytest.mark.parametrize(
    ('host', 'url'),
    [
        ('::1', 'ws://[::1]:8765'),
        ('fe80::1', 'ws://[fe80::1]:8765'),
        ('127.0.0.1', 'ws://127.0.0.1:8765'),
        ('localhost', 'ws://localhost:8765'),
    ],
)
def test_the_url_puts_an_ipv6_address_in_brackets(host, url):
    assert websocket_url(host, 8765) == url
