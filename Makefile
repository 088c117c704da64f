# Two commands do all the set-up on a fresh machine with Python 3.11+:
#   make run        the viewer on the default scene (installs what the viewer needs, nothing more)
#   make test       the whole test suite (adds the test extra: pytest, scipy, MeshLab, OpenGL, ...)
#   make test-fast  the fast subset, pytest -m "not slow" (docs/testing.md)
#   make bench      the benchmarks; rewrites docs/performance.md's table
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# One stamp per set of extras, each remade when pyproject.toml changes.
STAMP_RUN := $(VENV)/.installed-run
STAMP_TEST := $(VENV)/.installed-test
STAMP_BENCH := $(VENV)/.installed-bench
# The Khronos glTF validator (npm), for tests/test_export.py; without npm that test is skipped.
NPM_TOOLS := .npm-tools
NPM_STAMP := $(NPM_TOOLS)/.installed
GLTF_VALIDATOR := gltf-validator@2.0.0-dev.3.10

.PHONY: run test test-fast bench clean

# Each stage says what it does: on a fresh clone the installation takes a while and the
# first start compiles the kernels, and neither should look like a hang.
$(BIN)/python:
	@echo "shadelab: creating the virtual environment in $(VENV)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	@echo "shadelab: installing shadelab and what the viewer needs (pip lists each package as it goes)"
	$(BIN)/python -m pip install --progress-bar on -e .
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	@echo "shadelab: installing shadelab with its test extra (pip lists each package as it goes)"
	$(BIN)/python -m pip install --progress-bar on -e '.[test]'
	touch $@ $(STAMP_RUN) $(STAMP_BENCH)

$(STAMP_BENCH): pyproject.toml | $(BIN)/python
	@echo "shadelab: installing shadelab with its benchmark extra"
	$(BIN)/python -m pip install --progress-bar on -e '.[bench]'
	touch $@ $(STAMP_RUN)

$(NPM_STAMP):
	@if command -v npm >/dev/null 2>&1; then \
		npm install --prefix $(NPM_TOOLS) --no-audit --no-fund --silent $(GLTF_VALIDATOR) && touch $@ \
		|| echo "make: npm could not install $(GLTF_VALIDATOR); the glTF validator test will be skipped"; \
	else echo "make: npm not found; the glTF validator test will be skipped"; fi

# The Qt check names any missing X11 system library and its Debian/Ubuntu package, and
# stops here with the apt-get line, rather than letting Qt abort with a file name.
run: $(STAMP_RUN)
	@$(BIN)/python scripts/check_qt_libs.py
	@echo "shadelab: opening the viewer; on the first run it compiles its kernels and reports each step"
	@echo "          here and in the window; later starts take a second or two"
	$(BIN)/shadelab

# Two workers, a file each at a time (module fixtures run once; docs/testing.md); the 40
# slowest steps are listed at the end. TEST_JOBS=0 runs in one process; PYTEST_ARGS adds
# to pytest's arguments (e.g. make test PYTEST_ARGS=--update-file-seconds: the files'
# order for the workers refreshed from this run, tests/conftest.py).
TEST_JOBS ?= 2
PYTEST_ARGS ?=
PYTEST := QT_QPA_PLATFORM=offscreen $(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadfile --durations=40 $(PYTEST_ARGS)

# Python writes its bytecode (.pyc) for the tests: with PYTHONDONTWRITEBYTECODE set (as
# some containers do) every worker and every shadelab subprocess compiled every module it
# imported from source again, half of each worker's collection (docs/testing.md).
test test-fast: export PYTHONDONTWRITEBYTECODE :=

# First the kernel cache is filled on both cores, each kernel compiled once
# (tests/fill_kernel_cache.py: on a clean clone both workers compiled the same kernels at
# once), then pytest; the recipe's wall time is printed at the end, pass or fail.
test: $(STAMP_TEST) $(NPM_STAMP)
	@start=$$(date +%s); \
	$(BIN)/python tests/fill_kernel_cache.py; $(PYTEST); status=$$?; \
	echo "make test: $$(( $$(date +%s) - start )) s (kernel cache fill and pytest; the installs before not counted)"; \
	exit $$status

# The fill costs about 4 s of CPU when the cache is warm, and after a kernel edit it
# compiles on both cores what the subset would have compiled on one.
test-fast: $(STAMP_TEST)
	$(BIN)/python tests/fill_kernel_cache.py
	$(PYTEST) -m "not slow"

bench: $(STAMP_BENCH)
	$(BIN)/python benchmarks/bench_llvmpipe.py

clean:
	rm -rf $(VENV) $(NPM_TOOLS) build src/*.egg-info
