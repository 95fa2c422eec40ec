# On a fresh machine (Python 3.11, gcc, the package registries):
#   make demo   creates .venv, installs, builds the FMUs, runs the paper comparison
#   make test   creates .venv if needed, installs with test extras, runs ruff, mypy and the test suite
#   make check-wheel   builds the wheel, installs it in a fresh virtual environment outside the
#               repository and runs `ppc-cosim paper --stop 2` from an empty folder (a minute or two;
#               tests/packaging/check_wheel.py; CI runs it after make test)
# For the exit behaviour of the FMUs in C hosts (docs/known-issues.md; CI runs it too):
#   make check-exit   valgrind on the C hosts, FMI 2.0 and 3.0 (installed with apt-get when missing, as root) and
#                     50 runs of the threaded C host; prints the measured counts (a few minutes)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test check-wheel check-exit valgrind lint format fmus bench clean bytecode

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The editable install compiles nothing, and where PYTHONDONTWRITEBYTECODE is set Python never writes
# __pycache__: every ppc-cosim process (and each sweep worker) compiled src/ again (~0.1 s of CPU).
# compileall writes what is missing or stale; Python reads it whatever that variable says.
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q src

fmus: bytecode
	$(BIN)/ppc-cosim build --out fmus

demo: fmus
	$(BIN)/ppc-cosim paper --out results/paper

test: bytecode
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/python -m pytest

check-wheel: $(STAMP)
	$(BIN)/python -m pytest tests/packaging/check_wheel.py

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

valgrind:
	@command -v valgrind >/dev/null || { [ "$$(id -u)" = 0 ] && apt-get update -qq && apt-get install -y -qq valgrind; } \
		|| { echo "valgrind is missing and cannot be installed (not root): apt-get install valgrind" >&2; exit 1; }

check-exit: $(STAMP) valgrind
	$(BIN)/python -m pytest -s -p no:cacheprovider tests/interop/c_host/check_exit.py

bench: bytecode
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) results build dist src/*.egg-info fmus/*.fmu
