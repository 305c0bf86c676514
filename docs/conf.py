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

# math offline: MathJax 2.7 of jupyter-server-mathjax (TeX, AMS, HTML-CSS with the STIX web fonts
# it ships), copied into _static/mathjax (setup below). HTML-CSS, not Chromium's native MathML
# (which gives "Math Processing Error" on primes); its blank reference font is a data: URL instead
# of about:blank, which Chromium refuses with a console error
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
mathjax2_config = {
    "tex2jax": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]],
                "processEscapes": True, "processEnvironments": True},
    "MMLorHTML": {"prefer": "HTML"},
    "HTML-CSS": {"availableFonts": [], "preferredFont": None, "webFont": "STIX-Web", "imageFont": None, "scale": 92,
                 "styles": {"@font-face": {"font-family": "MathJax_Blank", "src": "url('data:font/woff;base64,')"}}},
    "showMathMenu": False, "messageStyle": "none",
    # no fast preview: its quick first pass, then the HTML-CSS pass over every formula in one chunk,
    # took over 60 s for model.md's ~1500 formulas in Chromium (1400 x 1000), 15 s without it
    "fast-preview": {"disabled": True},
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

# sphinx-book-theme (on pydata-sphinx-theme): every page of the site in the left sidebar, no
# launch or repository buttons (nothing that leaves the site)
html_theme = "sphinx_book_theme"
html_title = f"tetherlib {release}"
html_static_path = ["_static"]
html_favicon = "_static/favicon.svg"
html_css_files = ["tetherlib.css"]
html_theme_options = {
    "show_navbar_depth": 1, "max_navbar_depth": 2, "show_toc_level": 2, "home_page_in_toc": True,
    "use_download_button": False, "use_fullscreen_button": False, "use_repository_button": False,
    "use_source_button": False, "use_edit_page_button": False, "use_issues_button": False,
    "launch_buttons": {}, "navigation_with_keys": False, "icon_links": [],
}
html_context = {"default_mode": "light"}
html_show_sourcelink = False
html_copy_source = False


def _copy_mathjax(app, exception):
    if exception is None and app.builder.format == "html":
        from pathlib import Path

        from tetherlib.apps.site import copy_mathjax

        copy_mathjax(Path(app.outdir) / "_static")


def setup(app):
    app.connect("build-finished", _copy_mathjax)
