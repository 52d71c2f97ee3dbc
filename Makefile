# The two front doors: `make demo` runs the main job on the shipped examples, `make test` the suite.
# Each creates .venv on first use and installs what it needs.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean vsix robustness-figure

# `make demo` needs the core, the code generators, the simulation layer and the planner (`.[plan]`:
# `.[sim]` — SymPy, NumPy, SciPy, matplotlib — and OMPL's wheel); `make test` needs everything.
# Each stamp records one install, so the demo never
# pulls in the test tools, and pip shows what it fetches.
DEMO_STAMP := $(VENV)/.installed-demo-plan  # a new name: a .venv made for an older demo gets .[plan]

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(DEMO_STAMP): pyproject.toml | $(VENV)/bin/python
	@echo "==> installing dcml with its code generators, simulation and planning into $(VENV) (first run only; a minute or two)"
	$(PY) -m pip install --disable-pip-version-check --progress-bar on -e '.[plan]'
	touch $(DEMO_STAMP)

$(STAMP): pyproject.toml | $(VENV)/bin/python
	@echo "==> installing dcml with every extra and the test tools into $(VENV) (first run only; a few minutes)"
	$(PY) -m pip install --disable-pip-version-check --progress-bar on -e '.[dev]'
	touch $(STAMP) $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	@echo "==> checking every example"
	$(VENV)/bin/dcml-check examples
	@echo "==> the examples are in canonical layout (the paper's listings stay verbatim)"
	$(VENV)/bin/dcml fmt --check $(filter-out examples/listing%,$(wildcard examples/*.dcml))
	@echo "==> demonstration: the layout dcml fmt would give the paper's BART listing (nothing is written)"
	@$(VENV)/bin/dcml fmt --diff examples/listing4-bart.dcml 2>/dev/null; test $$? -eq 1  # exit 1: it would change, as intended
	@echo "==> what dcml info says of BART"
	$(VENV)/bin/dcml info examples/listing4-bart.dcml
	@echo "==> generating code for every example and every target"
	@# two runs: the paper's listings and their versions with values (bart.dcml, differential-drive.dcml)
	@# share class names, so the listings go to a folder of their own
	$(VENV)/bin/dcml generate $(filter-out examples/listing%,$(wildcard examples/*.dcml)) --target all -o build/generated >/dev/null
	$(VENV)/bin/dcml generate examples/listing*.dcml --target all -o build/generated/paper >/dev/null
	@echo "generated code for every example and target: build/generated/<target> (the paper's listings: build/generated/paper/)"
	@echo "==> exporting BART as an FMU (FMI 3.0, Model Exchange and Co-Simulation, built with the C compiler)"
	$(VENV)/bin/dcml generate --target fmu examples/bart.dcml -o build/fmu
	@echo "==> simulating BART driving an S-curve (examples/bart-s-curve.toml)"
	@mkdir -p build
	$(VENV)/bin/dcml simulate --scenario examples/bart-s-curve.toml -o build/bart-s-curve.csv --plot build/bart-s-curve.png
	@echo "the plot of BART's run: $(CURDIR)/build/bart-s-curve.png"
	@echo "==> planning BART through a corridor with OMPL (examples/bart-plan.toml; seeded, about a second)"
	$(VENV)/bin/dcml plan --scenario examples/bart-plan.toml -o build/bart-plan.csv --plot build/bart-plan.png
	@echo "the plot of BART's plan: $(CURDIR)/build/bart-plan.png"
	@echo "==> tracking that plan and its robustness: 1000 runs of ±3 % wheel radius and 0.02 rad of heading, open vs closed loop (examples/bart-robust.toml)"
	$(VENV)/bin/dcml track --scenario examples/bart-robust.toml --plot build/bart-robust.png
	@echo "the closed loop and the fan plot: $(CURDIR)/build/bart-robust.png, $(CURDIR)/build/bart-robust-fan.png"

# The README's robustness figures and docs/images/bart-robustness.png, made again (about 30 s).
robustness-figure: $(STAMP)
	$(PY) bench/bart_robustness.py

# The suite runs on TEST_JOBS workers (pytest-xdist; `auto`: one per processor, `make test TEST_JOBS=0`
# runs it in this process). A module's tests that share a fixture of their own stay on one worker
# (tests/conftest.py groups them for --dist loadgroup).
TEST_JOBS ?= auto

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check server tests bench
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadgroup

lint: $(STAMP)
	$(PY) -m ruff check .

# Benchmarks (not tests): figures go to bench/README.md. The C rows of bench_codegen need CasADi.
bench: $(STAMP)
	$(PY) bench/bench_core.py
	$(PY) -c "import casadi" 2>/dev/null || $(PY) -m pip install --quiet casadi
	$(PY) bench/bench_codegen.py
	$(PY) bench/bench_lsp.py
	$(PY) bench/bench_sim.py
	$(PY) bench/bench_analysis.py
	$(PY) bench/bench_plan.py --rows
	$(PY) bench/bench_mpc.py
	$(PY) bench/bench_sweep.py

# The VS Code extension, as CI builds it (Node 20 and npm): editors/vscode/dcml-<version>.vsix.
vsix:
	cd editors/vscode && npm ci --no-audit --no-fund && npm run compile && npx vsce package --allow-missing-repository

clean:
	rm -rf $(VENV) build dist .pytest_cache .hypothesis
