"""Sphinx configuration of granflow's API reference.

Build: ``sphinx-build -W --keep-going -b html docs/api build/api`` (``pip install -e ".[docs]"``).
The reference is generated from the packages themselves: ``index.rst`` names only the two
top-level packages and ``autosummary`` walks every module below them, so a module added or moved
appears without editing these files.
"""

import shutil
from pathlib import Path

import granflow

# autosummary writes a page per module into _generated; it starts empty on every build, so that
# a module removed or moved leaves no stale page behind.
shutil.rmtree(Path(__file__).parent / "_generated", ignore_errors=True)

project = "granflow"
author = "granflow contributors"
copyright = "granflow contributors"
release = version = granflow.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.viewcode"]

templates_path = ["_templates"]
exclude_patterns = ["_build"]

autosummary_generate = True
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"show-inheritance": True}

html_theme = "alabaster"
html_title = f"granflow {release} API reference"

# Docstrings whose reST is malformed in files being reworked elsewhere: each entry names one
# object and the text that reads as reST markup (``|x|`` is a substitution reference), and the
# build reads it escaped. An entry whose text is no longer in its docstring fails the build, so
# that it is removed once the docstring itself is fixed.
PENDING_DOCSTRING_FIXES = {
    "granflow.export.lammps": [("mu |F_n|", "mu ``|F_n|``")],
    "granflow.export.lammps.LammpsTypes": [
        ("|F_lammps / F_granflow - 1|", "``|F_lammps / F_granflow - 1|``")
    ],
    "granflow.record.rerun_log.particle_colors": [("speed |v|", "speed ``|v|``")],
    "granflow_builtins.record_rerun.RerunRecorder": [("(|v| over", "(``|v|`` over")],
}


def _apply_pending_fixes(app, what, name, obj, options, lines):
    fixes = PENDING_DOCSTRING_FIXES.get(name)
    if not fixes:
        return
    text = "\n".join(lines)
    for old, new in fixes:
        if old not in text:
            raise ValueError(f"conf.py PENDING_DOCSTRING_FIXES: {old!r} no longer in {name}")
        text = text.replace(old, new)
    lines[:] = text.split("\n")


def setup(app):
    app.connect("autodoc-process-docstring", _apply_pending_fixes)
