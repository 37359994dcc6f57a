"""The package's shape: no import circle, floors kept apart, one runner of the signals, and no
batch column read by a hand-written position.

Each is read from the sources (``ast``), not by importing them, and each checker is shown
to fail on a snippet that breaks its rule, so that a pass means something.
"""

import ast
from pathlib import Path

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
#: Not an executable: the worker processes of landing_dispersion --jobs ignore SIGINT, so that
#: Ctrl-C reaches the parent alone (an offline tool's pool, no ROS).
SIGNAL_EXCEPTIONS = {'parafoil_sim.dispersion.flights'}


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
