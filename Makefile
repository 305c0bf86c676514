# Two commands do everything on a fresh clone:
#   make reproduce   set up .venv (if missing), run every notebook headless, write results/
#   make test        set up .venv (if missing), check the layers (import-linter), run the unit
#                    tests and nbval over notebooks/
PY := .venv/bin/python
# nbval options and test paths are in pyproject.toml; xdist must keep a notebook on one worker
PYTEST_ARGS := -n 2 --dist loadfile

.PHONY: reproduce test notebooks venv

reproduce: $(PY)
	$(PY) -m tetherlib reproduce --out results/

test: $(PY)
	.venv/bin/lint-imports
	$(PY) -m pytest $(PYTEST_ARGS)

# re-execute the notebooks in place, so the stored outputs match the code
notebooks: $(PY)
	$(PY) -m tetherlib reproduce --inplace

venv: $(PY)

# created only when missing; delete .venv to rebuild it from environment.txt
$(PY):
	python3 -m venv .venv
	.venv/bin/pip install -r environment.txt
