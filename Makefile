# Tasrobot Twin — the two commands a fresh machine needs are `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.docs-installed

.PHONY: demo test test-slow test-study bench lint clean screenshots measurements docs

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# the install builds the C modules, twin._servo_loop, twin._joint_plant and twin._host_loop
# (setup.py): a changed source rebuilds them
$(STAMP): $(BIN)/python pyproject.toml setup.py twin/_servo_loop.c twin/_joint_plant.c twin/_host_loop.c
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/tasrobot demo --out demo.rrd

# on TEST_WORKERS pytest-xdist workers (one per core of the two-core machine; 0 runs in this
# process), each test file on one worker (tests/conftest.py groups them); bytecode is
# cached whatever PYTHONDONTWRITEBYTECODE says: each worker, command subprocess and notebook
# kernel imports the project, and without the cache compiles it again
TEST_WORKERS ?= 2

test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

# the headline studies marked `slow` (interval coverage, the calibration rebuild, ...),
# sized to run in CI after `make test`
test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

# the interval-coverage study (10 PRBS rotations on each of the 7 altered plants of
# identification.coverage.PLANTS, both methods: 70 grey-box runs; hours on a loaded machine)
test-study: $(STAMP)
	$(BIN)/python -m pytest -q -m study

# the demo's tabs and one replay in the real Rerun viewer, into docs/images/ (needs Xvfb and
# Mesa's Vulkan driver: apt-get install xvfb mesa-vulkan-drivers; exits 3 without a display)
screenshots: $(STAMP)
	$(BIN)/python -m tasrobot.screenshots --out docs/images

bench: $(STAMP)
	$(BIN)/tasrobot bench

# every twin figure the docs quote, measured into docs/measurements/ (stamped; ONLY=NAME[,NAME]
# regenerates some of them)
measurements: $(STAMP)
	$(BIN)/python -m tasrobot.measurements --out docs/measurements $(if $(ONLY),--only $(ONLY))

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# the manual and the API reference from the docstrings, into site/ (warnings are errors)
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache *.egg-info demo.rrd site
