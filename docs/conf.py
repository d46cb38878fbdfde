"""Sphinx configuration of hvaclab's documentation site.

Build it from the repository root (``pip install ".[docs]"`` first)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The guides (``docs/*.md``) are read as they are by myst-parser, the API reference is generated
from the docstrings (numpydoc style) by autosummary over the whole package, and the gallery's
scripts (``docs/gallery/plot_*.py``) run during the build (sphinx-gallery).
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
import sys
from pathlib import Path

# Figures are drawn off screen, by the docstrings' imports and by the gallery alike; set before
# anything imports matplotlib.
os.environ["MPLBACKEND"] = "Agg"

import matplotlib

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
# A source checkout builds its own code even where another hvaclab is installed.
sys.path.insert(0, str(HERE.parent / "src"))

import sphinx.ext.autosummary as autosummary  # noqa: E402
import sphinx.ext.autosummary.generate as autosummary_generate_module  # noqa: E402

import hvaclab  # noqa: E402

project = "hvaclab"
author = "hvaclab developers"
copyright = "hvaclab developers"
release = hvaclab.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
# docs/examples holds the user guide's TOML and shell examples (not pages); docs/gallery the
# gallery's sources, which sphinx-gallery turns into the pages under docs/auto_gallery.
exclude_patterns = ["_build", "examples", "gallery", "Thumbs.db", ".DS_Store"]

# -- The guides (Markdown) ------------------------------------------------------------------
# The guides link to their own sections (validation.md#en-14825-...): GitHub's anchors.
myst_heading_anchors = 4

# -- API reference -----------------------------------------------------------------------------
autosummary_generate = True
# Each name is documented once, in the module that defines it: a package's __all__ re-exports
# (hvaclab.control re-exports hvaclab.control.base.Controller) are not documented again.
autosummary_ignore_module_all = True
autosummary_imported_members = False
# The module template (docs/_templates/autosummary/module.rst) names each function and class of
# a module; a class's documentation lists its members.
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
# The [rl] extra is not installed where the site is built: its adapter's page is generated with
# Stable-Baselines3 mocked (hvaclab.interfaces.gym.sb3 subclasses its VecEnv).
autodoc_mock_imports = ["stable_baselines3"]
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types, and the units
add_module_names = False

numpydoc_show_class_members = False  # autodoc lists the members; numpydoc would list them twice
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = False
numpydoc_validation_checks: set[str] = set()
# Cross-references that do not resolve (a type written in prose, an attribute of a third-party
# class) are left as text, not warnings: nitpicky stays off.
nitpicky = False
# A numpydoc References section is the docstring's bibliography: its entries need not be cited
# in the text ([1]_), and docutils would warn for each one that is not.
suppress_warnings = ["ref.citation"]


def _submodule_first(import_by_name):
    """autosummary's ``import_by_name``, except that a dotted name that is an hvaclab module is
    that module. Two packages bind a submodule's name to its main function (``hvaclab.bench``
    re-exports ``kpis`` of ``hvaclab.bench.kpis``, ``hvaclab.weather`` ``tirana_year`` of
    ``hvaclab.weather.tirana_year``), and autosummary would otherwise document the function in
    place of the module's page."""

    def wrapped(name, prefixes=(None,)):
        for prefix in prefixes:
            full = f"{prefix}.{name}" if prefix else name
            if not full.startswith("hvaclab."):
                continue
            try:
                found = importlib.util.find_spec(full) is not None
            except ImportError:  # a parent is a module, not a package: not a module name
                found = False
            if found:
                return full, importlib.import_module(full), None, full
        return import_by_name(name, prefixes)

    return wrapped


autosummary.import_by_name = _submodule_first(autosummary.import_by_name)
autosummary_generate_module.import_by_name = _submodule_first(
    autosummary_generate_module.import_by_name
)

# -- Gallery -----------------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["gallery"],
    "gallery_dirs": ["auto_gallery"],
    # Every script runs when the site is built (not only those named plot_*).
    "filename_pattern": r".*\.py$",
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "remove_config_comments": True,
    # A cell's last value is shown when it is a table (a DataFrame's HTML), not as the repr of
    # the Axes that the plotting functions return.
    "capture_repr": ("_repr_html_",),
    "doc_module": ("hvaclab",),
    # Link each name to the module that defines it, where the API reference documents it.
    "prefer_full_module": {r"hvaclab"},
    "backreferences_dir": "api/backreferences",
    "show_memory": False,
    "download_all_examples": False,
    "min_reported_time": 1,
}

# -- HTML --------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"hvaclab {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path: list[str] = []
html_show_sourcelink = False


# -- Re-exported names -------------------------------------------------------------------------
# Docstrings name objects by the package that re-exports them (:func:`hvaclab.control.make`,
# :class:`hvaclab.design.Design`); each is documented once, in its defining module. These two
# hooks link such a name to its definition and list a package's re-exports on its page.


def _defining_name(name: str) -> str | None:
    """
    The name under which the API reference documents ``name`` (dotted, importable): the
    defining module and qualified name of its last class or function, then the rest
    (``hvaclab.control.ControllerSpec.design`` is documented as
    ``hvaclab.control.registry.ControllerSpec.design``); None when that is ``name`` itself,
    or not hvaclab's.
    """
    if not name.startswith("hvaclab"):
        return None
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        break
    else:
        return None
    defined = None
    for j in range(i, len(parts)):
        obj = getattr(obj, parts[j], None)
        if obj is None:
            break
        module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        if (inspect.isclass(obj) or inspect.isroutine(obj)) and isinstance(module, str):
            defined = ".".join([module, str(qualname), *parts[j + 1 :]])
    if defined is None or defined == name or not defined.startswith("hvaclab"):
        return None
    return defined


def _link_reexport(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    module = node.get("py:module")
    for name in ([f"{module}.{target}"] if module else []) + [target]:
        defined = _defining_name(name)
        if defined is not None:
            domain = env.get_domain("py")
            found = domain.resolve_xref(
                env, node["refdoc"], app.builder, node["reftype"], defined, node, contnode
            )
            if found is not None:
                return found
    return None


def _list_reexports(app, what, name, obj, options, lines):
    if what != "module" or not hasattr(obj, "__path__"):
        return
    defined = [_defining_name(f"{name}.{item}") for item in getattr(obj, "__all__", ())]
    if any(defined):
        lines += ["", ".. rubric:: Re-exported here", ""]
        lines += [f"- :py:obj:`{where}`" for where in defined if where is not None]
        lines.append("")


def setup(app):
    app.connect("missing-reference", _link_reexport)
    # After numpydoc's own handler (priority 500), which would read the table as a section.
    app.connect("autodoc-process-docstring", _list_reexports, priority=600)
