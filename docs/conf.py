"""Sphinx configuration of the tetherlib site (``make docs``, ``python -m tetherlib docs``).

The sources are staged by ``tetherlib.apps.site`` (this folder's pages, the README, the cleaned
notebooks); this file is used from here (``sphinx-build -c docs``). Nothing is loaded from the
network: MathJax 2 comes from the pinned ``jupyter-server-mathjax`` package, widgets' JavaScript
is off, the theme's fonts are its own.
"""
import tetherlib

project = "tetherlib"
author = "the tetherlib authors"
copyright = "the tetherlib authors"
release = version = tetherlib.__version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.napoleon",
              "sphinx.ext.mathjax"]
exclude_patterns = ["_generated/*", "**.ipynb_checkpoints", "_build"]
templates_path = []

# Markdown and notebooks: never executed again (the executed notebooks of make reproduce, or the
# stored outputs); LaTeX in $...$, $$...$$ and \begin{...} environments
nb_execution_mode = "off"
nb_ipywidgets_js = {}  # no widget manager from a CDN: widget views are replaced by a hint
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_dmath_double_inline = True
myst_heading_anchors = 4
myst_update_mathjax = False  # the MathJax 3 settings myst would add mean nothing to MathJax 2

# math offline: MathJax 2.7 of jupyter-server-mathjax, copied into _static/mathjax (setup below)
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
mathjax2_config = {
    "tex2jax": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]],
                "processEscapes": True, "processEnvironments": True},
    "HTML-CSS": {"availableFonts": ["TeX"], "imageFont": None, "webFont": "TeX"},
    "showMathMenu": False, "messageStyle": "none",
}

# the API reference: numpydoc docstrings through napoleon, one page per object
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "description"
autodoc_member_order = "bysource"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True
napoleon_use_rtype = False

html_theme = "pydata_sphinx_theme"
html_title = f"tetherlib {release}"
html_static_path = ["_static"]
html_css_files = ["tetherlib.css"]
html_theme_options = {
    "navigation_with_keys": False, "show_prev_next": True, "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"], "footer_end": [], "icon_links": [], "navbar_end": ["theme-switcher"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}
html_show_sourcelink = False
html_copy_source = False


def _copy_mathjax(app, exception):
    if exception is None and app.builder.format == "html":
        from pathlib import Path

        from tetherlib.apps.site import copy_mathjax

        copy_mathjax(Path(app.outdir) / "_static")


def setup(app):
    app.connect("build-finished", _copy_mathjax)
