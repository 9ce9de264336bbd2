"""The package's floors (issue 24), read from the source with ``ast`` so that
a lazy import inside a function counts like one at the top.

Every module stands on a floor; a module imports only modules on its own
floor or below, and no module reaches itself (no import cycle).  The wings
are floors: the pipeline (the steps of Algorithm 3) stands on the
exceptions alone, the families on the pipeline, the fit result above both,
the decisions and the fit above the result, what simulates and plots a fit
above that, and the vehicle studies and the command line at the top.  The
namespaces (``gfs_control``, ``gfs.algorithm``, a wing's ``__init__``)
collect names and stand apart."""

import ast
import pathlib

import gfs_control as gfs

PKG = pathlib.Path(gfs.__file__).parent

#: module name (dotted, below gfs_control) -> floor
FLOORS = {
    "exceptions": 0, "_blas": 0, "_face": 0,
    **{f"pipeline.{p.stem}": 1 for p in (PKG / "pipeline").glob("*.py")
       if p.stem != "__init__"},
    "families.road": 2, "families.wind": 2, "families.waves": 2,
    "noise": 3, "result": 3,
    "selection": 4, "evidence": 4, "matrix_search": 4, "multivariable": 4,
    "fitting": 5, "records": 5,
    "simulate": 6, "batch": 6, "plotting": 6, "filter_io": 6,
    "vehicles.quartercar": 7, "vehicles.halfcar": 7, "cli": 7, "__main__": 8,
}
#: namespaces: they gather names from every floor
NAMESPACES = {"__init__", "algorithm", "pipeline", "families", "vehicles"}


def _name(path):
    parts = path.relative_to(PKG).with_suffix("").parts
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(importer, level, module):
    """Dotted name below gfs_control of ``from <level dots><module>``."""
    parts = importer.split(".")
    if importer == "__init__":                  # the package itself
        base = []
    elif (PKG / pathlib.Path(*parts) / "__init__.py").exists():
        base = parts                            # a wing's __init__
    else:
        base = parts[:-1]                       # a module: its package
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _imports(path):
    me = _name(path)
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level >= 1:
            target = _resolve(me, node.level, node.module)
            names = [a.name for a in node.names]
            subs = {f"{target}.{n}" if target else n for n in names}
            found = {s for s in subs if s in FLOORS or s in NAMESPACES}
            out |= found or {target}
    return out - {me}


FILES = sorted(PKG.rglob("*.py"))
GRAPH = {_name(p): _imports(p) for p in FILES}


def _below(name):
    seen, todo = set(), [name]
    while todo:
        for d in GRAPH.get(todo.pop(), ()):
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


def test_every_module_has_a_floor():
    assert set(GRAPH) - NAMESPACES == set(FLOORS), (
        set(GRAPH) - NAMESPACES ^ set(FLOORS))


def test_the_import_graph_has_no_cycle():
    cycles = [m for m in GRAPH if m not in NAMESPACES and m in _below(m)]
    assert not cycles, cycles


def test_no_module_imports_a_higher_floor():
    bad = [(m, d) for m in FLOORS for d in GRAPH[m]
           if d in NAMESPACES or FLOORS[d] > FLOORS[m]]
    assert not bad, bad


def test_the_pipeline_stands_on_the_exceptions_alone():
    for m in FLOORS:
        if m.startswith("pipeline."):
            assert _below(m) <= {d for d in FLOORS if d.startswith("pipeline.")} | {
                "exceptions"}, (m, sorted(_below(m)))


def test_the_namespace_modules_are_the_pipeline_and_the_decisions():
    wings = {m.__name__.split(".")[1] for m in gfs.algorithm.MODULES}
    assert wings == {"pipeline", "selection", "evidence", "fitting", "records"}


def test_the_wings_keep_the_family_names():
    import gfs_control.road
    import gfs_control.wind
    import gfs_control.waves

    assert gfs.road is gfs_control.road
    assert gfs.wind.__name__ == "gfs_control.families.wind"
    assert gfs.waves is gfs_control.waves
