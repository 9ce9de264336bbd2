"""The package face: ``__all__``, its namespaces, ``help(gfs)`` and star
imports (issue 24: what a user calls on the face, the building blocks one
namespace away)."""

import importlib
import inspect
import pkgutil
import pydoc
import re

import gfs_control as gfs

# Submodules that are namespaces themselves, or the command line (whose
# ``main`` is the console script), or private.
_NOT_RE_EXPORTED = {"road", "wind", "waves", "algorithm", "vehicles", "cli",
                    "__main__"}
_NAMESPACES = ("algorithm", "vehicles", "road", "wind", "waves")


def _help_text():
    return pydoc.render_doc(gfs, renderer=pydoc.plaintext)


def _public_functions():
    return [n for n in gfs.__all__ if inspect.isroutine(getattr(gfs, n))]


def _section(text, title):
    """Body of one section of pydoc's text output (sections are unindented)."""
    m = re.search(rf"^{title}\n(.*?)(?=^\S|\Z)", text, re.M | re.S)
    assert m, f"no {title} section in help(gfs)"
    return m.group(1)


def test_all_starts_with_the_entry_point_and_its_result():
    assert gfs.__all__[:2] == ["fit_spectrum", "SpectrumFit"]


def test_the_face_is_small():
    assert len(gfs.__all__) <= 35, len(gfs.__all__)
    assert [n for n in gfs.__all__ if inspect.ismodule(getattr(gfs, n))] \
        == list(_NAMESPACES)


def test_every_name_in_all_exists_once():
    for space in (gfs, gfs.algorithm, gfs.vehicles):
        missing = [n for n in space.__all__ if not hasattr(space, n)]
        assert not missing, f"names in {space.__name__}.__all__ it lacks: {missing}"
        dup = sorted({n for n in space.__all__ if space.__all__.count(n) > 1})
        assert not dup, f"names listed twice in {space.__name__}.__all__: {dup}"
    both = set(gfs.__all__) & (set(gfs.algorithm.__all__)
                               | set(gfs.vehicles.__all__))
    assert not both, f"on the face and in a namespace: {sorted(both)}"


def test_every_public_submodule_name_is_one_namespace_away():
    """New names of the modules flow into the face or a namespace without
    editing it: every name of every submodule's ``__all__`` is on the face,
    in gfs.algorithm or in gfs.vehicles, and is the same object there."""
    modules = [m.name[len("gfs_control."):] for m in
               pkgutil.walk_packages(gfs.__path__, "gfs_control.")
               if not m.ispkg and not m.name.rsplit(".", 1)[1].startswith("_")
               and m.name.rsplit(".", 1)[1] not in _NOT_RE_EXPORTED]
    assert "pipeline.basis" in modules and len(modules) > 10, modules
    for name in modules:
        mod = importlib.import_module(f"gfs_control.{name}")
        for n in mod.__all__:
            homes = [s for s in (gfs, gfs.algorithm, gfs.vehicles)
                     if n in s.__all__]
            assert homes, f"gfs_control.{name}.{n} is in no namespace"
            assert getattr(homes[0], n) is getattr(mod, n), (name, n)


def test_building_blocks_are_not_on_the_face():
    for n in ("prepare_samples", "Scorer", "OrderSearch", "spectral_factor",
              "refine_filter", "quarter_car"):
        assert not hasattr(gfs, n), n
    assert gfs.algorithm.prepare_samples and gfs.vehicles.quarter_car


def test_namespaces_in_all_are_modules_with_their_own_all():
    for n in _NAMESPACES:
        mod = getattr(gfs, n)
        assert mod.__all__ and all(hasattr(mod, k) for k in mod.__all__), n


def test_star_import_gives_exactly_all():
    for space in ("gfs_control", "gfs_control.algorithm", "gfs_control.vehicles"):
        ns = {}
        exec(f"from {space} import *", ns)
        assert set(ns) - {"__builtins__"} == set(importlib.import_module(
            space).__all__), space
    ns = {}
    exec("from gfs_control import *", ns)
    assert ns["fit_spectrum"] is gfs.fit_spectrum


def test_help_names_fit_spectrum_before_any_other_function():
    """pydoc sorts its FUNCTIONS section by name (inspect.getmembers), so the
    curated order shows in the package docstring, which help() prints first."""
    text = _help_text()
    first = {n: m.start() for n in _public_functions()
             if (m := re.search(rf"\b{n}\b", text))}
    assert set(first) == set(_public_functions())
    assert min(first, key=first.get) == "fit_spectrum"
    listed = re.findall(r"^    (\w+)\(", _section(text, "FUNCTIONS"), re.M)
    assert sorted(listed) == sorted(_public_functions())
    assert len(text.splitlines()) < 3000     # 5026 lines with 127 names


def test_main_functions_named_in_the_docstring_exist():
    block = gfs.__doc__.split("Main functions\n--------------\n")[1].split("\n\n")[0]
    names = [n.strip() for line in block.splitlines() if not line.startswith(" ")
             for n in line.split(",")]
    assert names[0] == "fit_spectrum" and len(names) >= 8
    for n in names:
        assert n in gfs.__all__, f"{n} is named in gfs.__doc__ but not in gfs.__all__"
