# Every target bootstraps its own virtual environment, so a fresh clone needs only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test fuzz bench reproduce clean peers-env

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m ocp.demo

# Two workers (pytest-xdist), a test file to a worker, each converting on one
# thread (tests/conftest.py sets OCP_THREADS=1 in the workers): most of the
# suite is one thread of Python, and the machines have two cores.
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile

# The fuzz properties with ten times make test's examples (tests/fuzz/harness.py).
fuzz: $(STAMP)
	OCP_FUZZ_EXAMPLES=300 $(BIN)/python -m pytest -n 2 tests/fuzz

bench: $(STAMP)
	$(BIN)/python -m bench

# Optional: OpenSim 4.6 in its own environment, for the bench's peers
# (MocoInverse, Static Optimization).  `import opensim` and `import casadi`
# cannot share a process, so the bench drives it through a subprocess; make
# test never needs it.
PEERS := .venv-peers
PEERS_STAMP := $(PEERS)/.installed

$(PEERS_STAMP):
	$(PYTHON) -m venv $(PEERS)
	$(PEERS)/bin/pip install -q --upgrade pip
	$(PEERS)/bin/pip install -q opensim==4.6
	touch $(PEERS_STAMP)

peers-env: $(PEERS_STAMP)

# Every experiment of the paper (scenarios/paper/), its claims checked: results/paper/summary.{json,md}.
reproduce: $(STAMP)
	$(BIN)/python -m ocp reproduce --out results/paper

clean:
	rm -rf $(VENV) $(PEERS) build *.egg-info
