"""The package's shape: no import circle, floors, floors kept apart, one home for the Earth's
radii, one runner of the signals, and no batch column read by a hand-written position.

All are read from the sources (``ast``), not by importing them, and each checker is shown
to fail on a snippet that breaks its rule, so that a pass means something.
"""

import ast
import math
from pathlib import Path
import subprocess
import sys

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'parafoil_sim'
MODEL = PACKAGE / 'model'


# --- imports -----------------------------------------------------------------------------------


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(path): path for path in sorted(PACKAGE.rglob('*.py'))}


def imports_of(name: str, source: str, modules) -> set[str]:
    """The package's modules that ``source`` (module ``name``) imports, anywhere in its body.

    ``import a.b`` and ``from a import b`` name module a.b when it is one, else a; relative
    imports are resolved against ``name``. Imports inside functions count: a circle closed at
    call time is still a circle.
    """
    is_package = name in modules and modules[name].name == '__init__.py'
    package = name if is_package else name.rpartition('.')[0]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[: len(base) - (node.level - 1)]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                child = f'{target}.{alias.name}'
                found.add(child if child in modules else target)
    return {module for module in found if module in modules and module != name}


def import_graph(modules) -> dict[str, set[str]]:
    return {
        name: imports_of(name, path.read_text(encoding='utf-8'), modules)
        for name, path in modules.items()
    }


def find_cycle(graph: dict[str, set[str]]):
    """One import circle of ``graph`` as a list of modules (first = last), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for child in sorted(graph.get(node, ())):
            if state.get(child) == 1:
                return path[path.index(child) :] + [child]
            if child not in state:
                cycle = visit(child)
                if cycle:
                    return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_no_import_cycle_in_the_package():
    """No module of parafoil_sim imports, directly or through others, itself."""
    modules = _modules()
    graph = import_graph(modules)
    assert 'parafoil_sim.model.solver' in graph['parafoil_sim.model.warm_up']  # graph is read
    cycle = find_cycle(graph)
    assert cycle is None, 'import circle: ' + ' -> '.join(cycle)


def test_the_cycle_finder_finds_a_circle():
    modules = {'p': Path('__init__.py'), 'p.a': Path('a.py'), 'p.b': Path('b.py')}
    graph = {
        'p': set(),
        'p.a': imports_of('p.a', 'from . import b', modules),
        'p.b': imports_of('p.b', 'def f():\n    from .a import thing\n', modules),
    }
    assert graph == {'p': set(), 'p.a': {'p.b'}, 'p.b': {'p.a'}}
    assert find_cycle(graph) == ['p.a', 'p.b', 'p.a']


#: The packages of the offline command-line tools: each is a thin shell over the model and the
#: shared modules (model_options, result_files, figures, distributions, cli), never over another.
OFFLINE_TOOLS = ('offline', 'study', 'loads', 'calibration', 'envelope', 'dispersion')


def test_no_offline_tool_imports_another():
    """A tool that imports another's module breaks when that tool moves its code."""
    modules = _modules()
    graph = import_graph(modules)
    assert 'parafoil_sim.model_options' in graph['parafoil_sim.envelope.deploy_envelope']
    wrong = []
    for tool in OFFLINE_TOOLS:
        others = tuple(f'parafoil_sim.{t}' for t in OFFLINE_TOOLS if t != tool)
        for name, imported in sorted(graph.items()):
            if name == f'parafoil_sim.{tool}' or name.startswith(f'parafoil_sim.{tool}.'):
                wrong += [f'{name} -> {m}' for m in sorted(imported) if m.startswith(others)]
    assert wrong == []


#: The floors of the package, bottom first: a module on a floor imports only from its own
#: floor and those below (the model at the bottom imports nothing else of the package).
#: Packages and modules on no floor stand above them all.
FLOORS = ('model', 'sensors', 'flight_loop', 'guidance')


def floor_of(module: str) -> int:
    """The floor of a module of the package (len(FLOORS) above them all)."""
    parts = module.split('.')
    top = parts[1] if len(parts) > 1 else ''
    return FLOORS.index(top) if top in FLOORS else len(FLOORS)


def floor_breaches(graph: dict[str, set[str]]) -> list[str]:
    """The imports of ``graph`` that reach a higher floor than the importer's."""
    return [
        f'{name} -> {imported}'
        for name, imports in sorted(graph.items())
        for imported in sorted(imports)
        if floor_of(imported) > floor_of(name)
    ]


def test_each_floor_imports_only_its_own_and_those_below():
    """The model imports no sensor, the sensors no flight loop, guidance no node or tool."""
    graph = import_graph(_modules())
    assert 'parafoil_sim.model.kinematics' in graph['parafoil_sim.sensors.telemetry']
    assert 'parafoil_sim.flight_loop' in graph['parafoil_sim.guidance.flight']
    assert floor_breaches(graph) == []


def test_the_floor_check_finds_a_model_importing_a_sensor():
    modules = {
        'parafoil_sim.model.a': Path('a.py'),
        'parafoil_sim.sensors.b': Path('b.py'),
        'parafoil_sim.node.c': Path('c.py'),
    }
    snippets = {
        'parafoil_sim.model.a': 'def f():\n    from ..sensors.b import x\n',
        'parafoil_sim.sensors.b': 'from parafoil_sim.model import a\n',
        'parafoil_sim.node.c': 'from parafoil_sim.sensors import b\n',
    }
    graph = {name: imports_of(name, source, modules) for name, source in snippets.items()}
    assert floor_breaches(graph) == ['parafoil_sim.model.a -> parafoil_sim.sensors.b']


#: The facts of the flight loop and the module that holds each (model/stepper.py: the steps,
#: the switch to the glide's and the phases the node and the guidance share).
FLIGHT_LOOP_FACTS = {
    name: 'model/stepper.py'
    for name in ('GLIDE_STEP_S', 'MAX_STEP_S', 'MIN_STEP_S', 'STEPS_PER_STAGE', 'PHASE_OF_STAGE')
}


def module_assignments(source: str) -> set[str]:
    """The names ``source`` assigns at module level (``X = ...``, ``X: T = ...``)."""
    names = set()
    for node in ast.parse(source).body:
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, 'target', None)]
        names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


def test_the_flight_loop_facts_are_written_once():
    """The glide step, the node's opening steps and the phase of each stage: one home each."""
    where: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob('*.py')):
        for name in module_assignments(path.read_text(encoding='utf-8')):
            if name in FLIGHT_LOOP_FACTS:
                where.setdefault(name, []).append(str(path.relative_to(PACKAGE)))
    assert where == {name: [home] for name, home in FLIGHT_LOOP_FACTS.items()}


def test_module_assignments_are_read():
    source = 'A = 1\nB: int = 2\ndef f():\n    C = 3\n'
    assert module_assignments(source) == {'A', 'B'}


# --- the Earth's radii -------------------------------------------------------------------------

#: The one module that defines the ellipsoid and its radii of curvature.
GEODESY = PACKAGE / 'model' / 'geodesy.py'
#: Numbers that only an Earth model uses: radii between the polar (6 356 752 m) and the
#: equatorial (6 378 137 m) ones, the mean radii in between, WGS 84's first eccentricity
#: squared and inverse flattening.
EARTH_NUMBERS = (6.69437999014e-3, 6.6943799901413e-3, 298.257223563)
#: The names of geodesy's constants: only the module that defines them computes with them.
EARTH_NAMES = ('WGS84_A_M', 'WGS84_E2')


def earth_radius_uses(source: str) -> list[str]:
    """Where ``source`` defines or computes an Earth radius: its numbers or geodesy's names."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            value = node.value
            if not isinstance(value, bool) and (
                6.35e6 <= abs(value) <= 6.39e6
                or any(math.isclose(value, n, rel_tol=1e-9) for n in EARTH_NUMBERS)
            ):
                found.append((node.lineno, node.col_offset, repr(value)))
        name = node.id if isinstance(node, ast.Name) else getattr(node, 'attr', None)
        if isinstance(node, ast.alias):
            name = node.name
        if name in EARTH_NAMES:
            found.append((node.lineno, getattr(node, 'col_offset', 0), name))
    return [f'line {line}: {text}' for line, _, text in sorted(found)]


def test_only_geodesy_computes_an_earth_radius():
    """A second WGS 84 (or a sphere) elsewhere would place the load by another Earth."""
    assert earth_radius_uses(GEODESY.read_text(encoding='utf-8'))  # the checker sees them
    wrong = {
        str(path.relative_to(PACKAGE)): uses
        for path in sorted(PACKAGE.rglob('*.py'))
        if path != GEODESY
        for uses in [earth_radius_uses(path.read_text(encoding='utf-8'))]
        if uses
    }
    assert wrong == {}


def test_the_radius_check_finds_a_second_ellipsoid():
    snippet = (
        'import math\n'
        'from .geodesy import WGS84_E2\n'
        'A = 6378137.0\n'
        'def radii(lat):\n'
        '    w = 1.0 - WGS84_E2 * math.sin(lat) ** 2\n'
        '    return A * (1.0 - 6.69437999014e-3) / w**1.5, 6371008.8\n'
        'SCALE = 1000.0\n'
    )
    assert earth_radius_uses(snippet) == [
        'line 2: WGS84_E2',
        'line 3: 6378137.0',
        'line 5: WGS84_E2',
        'line 6: 0.00669437999014',
        'line 6: 6371008.8',
    ]


#: Packages that must not import one another's modules: (importer, imported).
SEPARATE_FLOORS = (('live', 'recorder'),)


def crossings(graph: dict[str, set[str]], importer: str, imported: str) -> list[str]:
    """Imports from package ``parafoil_sim.<importer>`` into ``parafoil_sim.<imported>``."""
    source, target = f'parafoil_sim.{importer}', f'parafoil_sim.{imported}'
    return [
        f'{name} -> {module}'
        for name, modules in sorted(graph.items())
        if name == source or name.startswith(f'{source}.')
        for module in sorted(modules)
        if module == target or module.startswith(f'{target}.')
    ]


@pytest.mark.parametrize(('importer', 'imported'), SEPARATE_FLOORS)
def test_separate_floors_do_not_import_each_other(importer, imported):
    """live_view serves what the recorder records, from the shared modules, not the recorder's."""
    graph = import_graph(_modules())
    assert graph[f'parafoil_sim.{importer}.channels']  # the graph is read
    assert crossings(graph, importer, imported) == []


def test_the_floor_check_finds_a_crossing():
    modules = {
        'parafoil_sim.live.channels': Path('channels.py'),
        'parafoil_sim.recorder': Path('__init__.py'),
        'parafoil_sim.recorder.message_definitions': Path('message_definitions.py'),
    }
    old = 'from ..recorder import message_definitions\n'  # live/channels.py before issue 25
    graph = {'parafoil_sim.live.channels': imports_of('parafoil_sim.live.channels', old, modules)}
    assert crossings(graph, 'live', 'recorder') == [
        'parafoil_sim.live.channels -> parafoil_sim.recorder.message_definitions'
    ]


# --- signal handlers ---------------------------------------------------------------------------

#: The one module that sets SIGINT and SIGTERM handlers for the executables.
RUNNER = 'parafoil_sim.ros_runner'
#: None since issue 27: landing_dispersion's pool of processes (whose workers ignored SIGINT)
#: is Dask's now (parafoil_sim.cli_studies).
SIGNAL_EXCEPTIONS: set = set()


def signal_handler_calls(source: str) -> list[str]:
    """Calls that set a signal handler: ``signal.signal(...)``, ``signal(...)`` imported."""
    tree = ast.parse(source)
    bare = {
        alias.asname or alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.module == 'signal'
        for alias in node.names
        if alias.name == 'signal'
    }
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        attribute = (
            isinstance(func, ast.Attribute)
            and func.attr == 'signal'
            and isinstance(func.value, ast.Name)
            and func.value.id == 'signal'
        )
        if attribute or (isinstance(func, ast.Name) and func.id in bare):
            found.append((node.lineno, f'line {node.lineno}: {ast.unparse(node)}'))
    return [text for _, text in sorted(found)]


def test_only_the_runner_sets_signal_handlers():
    """SIGINT and SIGTERM are handled the same way in every executable: by the runner."""
    modules = _modules()
    assert signal_handler_calls(modules[RUNNER].read_text(encoding='utf-8'))  # it does
    wrong = {}
    for name, path in modules.items():
        if name == RUNNER or name in SIGNAL_EXCEPTIONS:
            continue
        calls = signal_handler_calls(path.read_text(encoding='utf-8'))
        if calls:
            wrong[name] = calls
    assert wrong == {}


def test_the_signal_check_finds_a_handler():
    old = (  # live/live_view.py before issue 25
        'import signal\n'
        'previous = {\n'
        '    s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)\n'
        '}\n'
        'from signal import signal as handle\n'
        'handle(2, None)\n'
    )
    assert signal_handler_calls(old) == [
        'line 3: signal.signal(s, lambda *_: stop.set())',
        'line 6: handle(2, None)',
    ]
    assert signal_handler_calls('process.send_signal(signal.SIGINT)\n') == []


# --- batch columns -----------------------------------------------------------------------------

#: The names the batch and the definition give a drop's row of inputs or the sample array.
SAMPLE_ARRAYS = {'samples', 'values', 'rows', 'x'}
#: Where the batch reads them: its Python side, its kernel and the definition it calls.
BATCH_SOURCES = ('batch.py', 'kernels.py', 'dynamics.py')


def literal_column_reads(source: str) -> list[str]:
    """Subscripts of a sample array whose index holds an integer literal (``x[3, i]``)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
            if node.value.id in SAMPLE_ARRAYS:
                literals = [
                    n
                    for n in ast.walk(node.slice)
                    if isinstance(n, ast.Constant) and isinstance(n.value, int)
                ]
                if literals:
                    found.append(f'line {node.lineno}: {ast.unparse(node)}')
    return found


def _sample_reads(source: str) -> int:
    return sum(
        isinstance(node, ast.Subscript)
        and isinstance(node.value, ast.Name)
        and node.value.id in SAMPLE_ARRAYS
        for node in ast.walk(ast.parse(source))
    )


@pytest.mark.parametrize('name', BATCH_SOURCES)
def test_batch_reads_no_column_by_a_literal_index(name):
    """Every read of a drop's inputs goes through COLUMN (derived from INPUT_SPECS)."""
    source = (MODEL / name).read_text(encoding='utf-8')
    assert _sample_reads(source) > 0  # the names above are the ones the file uses
    assert literal_column_reads(source) == []


def test_the_column_check_finds_a_literal_index():
    snippet = (
        'def batch_peaks(samples, out):\n'
        '    for i in range(samples.shape[0]):\n'
        '        speed = samples[i, 3]\n'
        '        values = samples[i]\n'
        '        angle = values[COLUMN.deploy_angle_deg]\n'
        '        altitude = values[11]\n'
    )
    assert literal_column_reads(snippet) == ['line 3: samples[i, 3]', 'line 6: values[11]']


def test_columns_follow_the_spec_list():
    from parafoil_sim.model.input_specs import COLUMN, INPUT_ORDER, INPUT_SPECS
    from parafoil_sim.model.parameters import OpeningInputs

    assert INPUT_ORDER == tuple(spec.name for spec in INPUT_SPECS)
    assert tuple(COLUMN) == tuple(range(len(INPUT_SPECS)))
    assert COLUMN._fields == INPUT_ORDER
    inputs = OpeningInputs()
    assert inputs.row() == tuple(spec.default for spec in INPUT_SPECS)
    assert [field for field in OpeningInputs.__dataclass_fields__] == list(INPUT_ORDER)


# The commands that fly one drop or nothing start without scipy: scipy.integrate cost
# ``deploy`` 0.8 of its 2.7 s when it came in through node/drop_session.py (issue 25), and
# scipy.integrate and scipy.optimize (the continuation below the ground, the rigid body's
# trim) 0.3 to 0.8 s of ``simulate_opening``'s 0.7 s (issue 25, stop 29). Each module is
# imported in a fresh interpreter; the check is shown to find the import by the studies'
# distributions, which do need it.
SCIPY = 'scipy'
WITHOUT_SCIPY = (
    'parafoil_sim.node.deploy_client',
    'parafoil_sim.node.homing_guidance',
    'parafoil_sim.node.opening_node',
    'parafoil_sim.offline.simulate_opening',
)


def imports_in_a_fresh_interpreter(module: str) -> set:
    done = subprocess.run(
        [sys.executable, '-c', f'import sys, {module}; print(" ".join(sys.modules))'],
        capture_output=True,
        text=True,
        check=True,
    )
    return set(done.stdout.split())


@pytest.mark.parametrize('module', WITHOUT_SCIPY)
def test_one_drop_commands_import_no_scipy(module):
    assert SCIPY not in imports_in_a_fresh_interpreter(module)


def test_the_scipy_import_check_finds_the_distributions_s():
    assert SCIPY in imports_in_a_fresh_interpreter('parafoil_sim.distributions')
