"""Sphinx configuration of phocp's API reference (``python -m sphinx -W -b html docs docs/_build/html``)."""
import phocp

project = "phocp"
author = "phocp contributors"
release = version = phocp.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon",
              "matplotlib.sphinxext.plot_directive"]   # docs/air.rst draws its figure at build time
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 100)]
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = True
exclude_patterns = ["_build"]
html_theme = "alabaster"
