"""The package's floors (issue 24): no import cycle between its modules,
counting the imports inside functions, and nothing of the algorithm or the
fit result imports what stands above it (the face's batches, files, plots,
simulation and vehicle studies).  Read from the source with ``ast``, so a
lazy import inside a function counts like one at the top."""

import ast
import pathlib

import gfs_control as gfs

PKG = pathlib.Path(gfs.__file__).parent
MODULES = sorted(p.stem for p in PKG.glob("*.py"))

#: What stands above the fit result: the face's own modules and the studies.
ABOVE_RESULT = {"__init__", "__main__", "cli", "batch", "filter_io",
                "plotting", "records", "simulate", "quartercar", "halfcar",
                "vehicles", "algorithm"}


def _imports(name):
    """Modules of the package that module `name` imports, anywhere in it."""
    out = set()
    for node in ast.walk(ast.parse((PKG / f"{name}.py").read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out |= {a.name for a in node.names if a.name in MODULES}
    return out - {name}


GRAPH = {m: _imports(m) for m in MODULES}


def _below(name):
    """Everything `name` imports, directly or not."""
    seen, todo = set(), [name]
    while todo:
        for d in GRAPH[todo.pop()]:
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


def test_the_import_graph_has_no_cycle():
    cycles = [m for m in MODULES if m in _below(m)]
    assert not cycles, {m: sorted(GRAPH[m] & {c for c in cycles}) for m in cycles}


def test_the_fit_result_stands_below_what_uses_it():
    assert not (_below("result") & ABOVE_RESULT), _below("result") & ABOVE_RESULT
    assert not (_below("selection") & ABOVE_RESULT)
    assert not (_below("multivariable") & ABOVE_RESULT)


def test_the_algorithm_imports_nothing_above_it():
    for m in gfs.algorithm.MODULES:
        name = m.__name__.rpartition(".")[2]
        bad = _below(name) & ABOVE_RESULT
        assert not bad, (name, sorted(bad))


def test_the_families_stand_below_the_fit():
    for name in ("road", "wind", "waves"):
        assert not (_below(name) & {"fitting", "selection", "result",
                                    "simulate", "plotting"}), name
