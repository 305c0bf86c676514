# Two commands do everything on a fresh clone:
#   make reproduce   set up .venv (if missing), run every notebook headless, write results/ and
#                    build the documentation site into results/site/
#   make test        set up .venv (if missing), check the layers (import-linter), run the unit
#                    tests and nbval over notebooks/, except those marked slow (nbval of nb 12)
#   make test-all    every test: make test with the slow ones, make docs, make test-browser (CI: .ci/run)
# and more:
#   make docs          the documentation site alone (results/site/index.html) from the executed
#                      notebooks of make reproduce, or the stored ones; executes nothing
#   make test-browser  real-browser tests: JupyterLab, the app and the site in Debian's Chromium
#   make app           the explorer as a web app on 127.0.0.1 (APP_ARGS="--port 8866 --no-browser")
#   make notebooks     re-execute the notebooks in place (their stored outputs)
#   make parameters    rewrite docs/parameters.md from the parameters' declaration (tetherlib/model/declare.py)
#   make compile       numba's one-time compile of the kernels on both cores (the targets above start with it)
PY := .venv/bin/python
# nbval options and test paths are in pyproject.toml; xdist must keep a notebook on one worker
PYTEST_ARGS := -n 2 --dist loadfile

.PHONY: compile reproduce test test-all test-slow test-browser app notebooks venv docs parameters

# `compile` first: numba's one-time compile of a fresh clone on both cores (tetherlib/apps/precompile.py;
# a second or two once the kernels are cached)
reproduce: $(PY)
	$(PY) -m tetherlib compile
	$(PY) -m tetherlib reproduce --out results/

# Sphinx + myst-nb, warnings as errors, every local link checked (tetherlib/apps/site.py)
docs: $(PY)
	$(PY) -m tetherlib docs --out results/site

# the tests marked slow (pyproject.toml; notebooks/conftest.py SLOW_NOTEBOOKS) are left out here
test: $(PY)
	.venv/bin/lint-imports
	$(PY) -m tetherlib compile
	$(PY) -m pytest $(PYTEST_ARGS) -m "not slow"

test-slow: $(PY)
	$(PY) -m tetherlib compile
	$(PY) -m pytest $(PYTEST_ARGS) -m slow

# every test, the one command CI runs (.ci/run): layers, unit tests and nbval (slow ones included),
# the documentation site, then the browser tests on the site it built
test-all: test test-slow docs
	TETHERLIB_SITE=results/site $(MAKE) test-browser

# Playwright drives Debian's Chromium (it cannot download a browser of its own here); the tests
# start JupyterLab, the app and the built site on 127.0.0.1 (a few minutes in all)
CHROMIUM := /usr/bin/chromium
CHROMIUM_LOG := $${TMPDIR:-/tmp}/tetherlib-apt-chromium.log
test-browser: $(PY)
	@test -x $(CHROMIUM) || { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium; } \
		>$(CHROMIUM_LOG) 2>&1 || { echo "test-browser: $(CHROMIUM) is missing and 'apt-get install -y chromium' failed (log: $(CHROMIUM_LOG))"; exit 1; }
	$(PY) -m pytest tests/browser -p no:xdist

app: $(PY)
	$(PY) -m tetherlib app $(APP_ARGS)

# re-execute the notebooks in place, so the stored outputs match the code
notebooks: $(PY)
	$(PY) -m tetherlib compile
	$(PY) -m tetherlib reproduce --inplace

parameters: $(PY)
	$(PY) -m tetherlib params --write docs/parameters.md

venv: $(PY)

compile: $(PY)
	$(PY) -m tetherlib compile

# created only when missing; delete .venv to rebuild it from environment.txt. uv (pinned there too)
# installs the pins in ~20 s where pip takes ~2 minutes. Byte-compiled at install: left to the first
# imports, a fresh clone's tests took 361 s instead of 220 s (measured twice, cause not pinned down)
UV := $(shell grep -m1 '^uv==' environment.txt)
$(PY):
	python3 -m venv .venv
	.venv/bin/pip install -q $(UV)
	.venv/bin/uv pip install -q --compile-bytecode --python $(PY) -r environment.txt
