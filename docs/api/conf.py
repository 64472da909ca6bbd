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
