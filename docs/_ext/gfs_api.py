"""Write the API reference pages from ``gfs_control.__all__`` before a build.

Every public name gets a page (an autosummary stub) under the name users
call it by (``gfs_control.fit_spectrum``, ``gfs_control.algorithm.Scorer``),
grouped by the submodule that defines it, under the module's first sentence
and its docstring: the face on the index page, each namespace
(``gfs_control.algorithm``, ``vehicles``, ``road``, ``wind``, ``waves``) on
a page of its own.  Names added to a submodule's ``__all__`` appear here
without an edit.  The pages go to ``docs/api/``, which is not in git.
"""

import inspect
import os
import re
import sys

from sphinx.pycode import ModuleAnalyzer

_INTRO = """\
API reference
=============

.. currentmodule:: {pkg}

The names a user calls, as ``import {pkg} as gfs`` gives them:
``gfs.fit_spectrum``, ``gfs.SpectrumFit``, ....  The pages are generated from
the docstrings, whose examples run as doctests in the test suite.  The face
comes first, grouped by the module that implements each name; then the
namespaces: ``gfs.algorithm`` holds the building blocks of the pipeline, by
step of Algorithm 3, ``gfs.vehicles`` the vehicle studies, ``gfs.road``,
``gfs.wind`` and ``gfs.waves`` the spectrum families.

"""


def _paragraphs(module):
    doc = inspect.getdoc(module) or ""
    return [p for p in doc.split("\n\n") if p.strip()]


def _rst_problems(text):
    """docutils' warnings and errors for `text` (Sphinx roles stripped), as
    ``line: message`` strings; empty if it parses cleanly."""
    import docutils.core
    import docutils.utils
    plain = re.sub(r":[\w:]+:`([^`]*)`", r"``\1``", text)
    problems = []
    settings = {"report_level": 5, "halt_level": 5, "warning_stream": False}
    doctree = docutils.core.publish_doctree(plain, settings_overrides=settings)
    for msg in doctree.findall(docutils.nodes.system_message):
        if msg["level"] >= docutils.utils.Reporter.WARNING_LEVEL:
            problems.append(f"line {msg.get('line', '?')}: {msg.children[0].astext()}")
    return problems


def _body(module):
    """A module docstring after its first sentence, if it is valid
    reStructuredText; otherwise nothing, and a message saying why (a module
    docstring is not API, so it does not fail the build)."""
    paras = _paragraphs(module)[1:]
    text = "".join(p + "\n\n" for p in paras)
    problems = _rst_problems(text) if text else []
    if problems:
        print(f"gfs_api: docstring of module {module.__name__} left out of the API "
              f"page, not valid reStructuredText: {'; '.join(problems)}", file=sys.stderr)
        return ""
    return text


def _heading(module):
    """First sentence of a module docstring, as a section title."""
    paras = _paragraphs(module)
    text = " ".join(paras[0].split()).rstrip(".") if paras else module.__name__
    return f"{text}\n{'-' * len(text)}\n\n"


def _table(names, toctree=True):
    opts = "   :toctree: generated\n" if toctree else ""
    return ".. autosummary::\n" + opts + "\n" + "".join(f"   {n}\n" for n in names) + "\n"


def _is_data(obj):
    return not (inspect.ismodule(obj) or inspect.isclass(obj) or callable(obj))


def _data(module, name, obj):
    """A ``.. data::`` entry under the package name, with the ``#:`` comment
    of the defining module (autodata would only look in the package)."""
    doc = ModuleAnalyzer.for_module(module.__name__).find_attr_docs().get(("", name), [])
    body = "".join(f"   {line}\n" for line in doc).rstrip()
    return f".. data:: {name}\n   :value: {obj!r}\n\n{body}\n\n"


def _home(name, namespace, modules):
    """The module that defines a public name of `namespace` (classes and
    functions know it; data: the first of `modules` whose ``__all__`` lists
    it)."""
    obj = getattr(namespace, name)
    defined = getattr(obj, "__module__", None)
    if not _is_data(obj) and defined in sys.modules:
        return sys.modules[defined]
    for m in modules:
        if name in getattr(m, "__all__", ()):
            return m
    return namespace


def _grouped(namespace, names, modules, stubs_in, declared):
    """Sections of `names` of `namespace`, one per defining module (in the
    order of `modules`, others after), each with the module's first
    sentence and docstring; a module in `declared` (a set, updated) is
    described where it came first and referred to here (``:no-index:``)."""
    groups = {m: [] for m in modules}
    for n in names:
        groups.setdefault(_home(n, namespace, modules), []).append(n)
    parts = []
    for mod, members in groups.items():
        if not members:
            continue
        again = "   :no-index:\n" if mod.__name__ in declared else ""
        declared.add(mod.__name__)
        parts += [_heading(mod), f".. py:module:: {mod.__name__}\n{again}\n",
                  f".. currentmodule:: {stubs_in}\n\n", _body(mod),
                  _table([n for n in members
                          if not _is_data(getattr(namespace, n))])]
        parts += [_data(mod, n, getattr(namespace, n)) for n in members
                  if _is_data(getattr(namespace, n))]
    return parts


def write_api(outdir, package="gfs_control"):
    """Write ``index.rst`` (the package face, grouped by defining module)
    and a page per namespace module into `outdir` (grouped the same way
    where the namespace lists its ``MODULES``, as ``gfs.algorithm`` does);
    remove stubs of names that left ``__all__``.  Returns ``{file: text}``."""
    pkg = __import__(package)
    names = list(pkg.__all__)
    namespaces = [n for n in names if inspect.ismodule(getattr(pkg, n))]
    api = [n for n in names if n not in namespaces]
    order = [m for m in (sys.modules.get(f"{package}.{k}") for k in (
        "exceptions", "fitting", "result", "records", "batch",
        "multivariable", "pipeline.response", "pipeline.basis", "simulate",
        "vehicles.quartercar", "filter_io", "plotting")) if m is not None]
    parts = [_INTRO.format(pkg=package), "Main functions\n--------------\n\n",
             _table([n for n in api if not _is_data(getattr(pkg, n))],
                    toctree=False)]
    declared = set()
    parts += _grouped(pkg, api, order, package, declared)
    if namespaces:
        parts += ["Namespaces\n----------\n\n.. toctree::\n   :maxdepth: 1\n\n"]
        parts += [f"   {n}\n" for n in namespaces]
    pages = {"index.rst": "".join(parts)}
    stubs = {f"{package}.{n}" for n in api if not _is_data(getattr(pkg, n))}

    for n in namespaces:
        mod = getattr(pkg, n)
        title = f"``{mod.__name__}``"
        head = [f"{title}\n{'=' * len(title)}\n\n",
                f".. automodule:: {mod.__name__}\n   :no-members:\n\n"]
        if hasattr(mod, "MODULES"):
            body = _grouped(mod, list(mod.__all__), list(mod.MODULES),
                            mod.__name__, declared)
            # the sections declared their modules; names stay under this one
            pages[f"{n}.rst"] = "".join(head + body)
        else:
            pages[f"{n}.rst"] = "".join(head + ["Contents\n--------\n\n",
                                                _table(list(mod.__all__))])
        stubs |= {f"{mod.__name__}.{k}" for k in mod.__all__
                  if not _is_data(getattr(mod, k))}

    os.makedirs(outdir, exist_ok=True)
    for old in os.listdir(outdir):               # namespaces that went away
        if old.endswith(".rst") and old not in pages:
            os.remove(os.path.join(outdir, old))
    gen = os.path.join(outdir, "generated")
    if os.path.isdir(gen):                       # names that went away
        for old in os.listdir(gen):
            if old.endswith(".rst") and old[:-4] not in stubs:
                os.remove(os.path.join(gen, old))
    for fname, text in pages.items():
        path = os.path.join(outdir, fname)
        if not os.path.exists(path) or open(path).read() != text:
            with open(path, "w") as f:           # unchanged pages stay cached
                f.write(text)
    return pages


#: Where a bare name in a docstring is looked up, in this order: the face,
#: then the namespaces that hold the rest (``:func:`prepare_samples```
#: finds ``gfs_control.algorithm.prepare_samples``).
_SPACES = ("gfs_control.", "gfs_control.algorithm.", "gfs_control.vehicles.")


def _resolve(app, env, node, contnode):
    """A cross-reference Sphinx did not resolve, tried on the face and in
    the namespaces (the docstrings name the building blocks bare)."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    rest = target[len("gfs_control."):] if target.startswith("gfs_control.") else target
    domain = env.get_domain("py")
    for space in _SPACES:
        if space + rest in domain.objects:
            return domain.resolve_xref(env, node["refdoc"], app.builder,
                                       node["reftype"], space + rest, node,
                                       contnode)
    return None


def setup(app):
    """The Sphinx extension: bare names resolved on the face or in the
    namespaces (``extensions = [..., "gfs_api"]``)."""
    app.connect("missing-reference", _resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
