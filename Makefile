# Two commands do all the set-up on a fresh machine with Python 3.11+:
#   make run    the viewer on the default scene
#   make test   the whole test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The Khronos glTF validator (npm), for tests/test_export.py; without npm that test is skipped.
NPM_TOOLS := .npm-tools
NPM_STAMP := $(NPM_TOOLS)/.installed
GLTF_VALIDATOR := gltf-validator@2.0.0-dev.3.10

.PHONY: run test bench clean

# Each stage says what it does: on a fresh clone the installation takes minutes and the
# first start compiles the kernels, and neither should look like a hang.
$(STAMP): pyproject.toml
	@echo "shadelab: [1/3] creating the virtual environment in $(VENV)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	@echo "shadelab: [2/3] installing shadelab and its dependencies (pip lists each package as it goes)"
	$(BIN)/python -m pip install --progress-bar on -e '.[test,bench]'
	touch $(STAMP)

$(NPM_STAMP):
	@if command -v npm >/dev/null 2>&1; then \
		npm install --prefix $(NPM_TOOLS) --no-audit --no-fund --silent $(GLTF_VALIDATOR) && touch $@ \
		|| echo "make: npm could not install $(GLTF_VALIDATOR); the glTF validator test will be skipped"; \
	else echo "make: npm not found; the glTF validator test will be skipped"; fi

run: $(STAMP)
	@echo "shadelab: [3/3] opening the viewer; on the first run it compiles its kernels (one to two minutes on"
	@echo "          two cores) and reports each step here and in the window; later starts take a second or two"
	$(BIN)/shadelab

test: $(STAMP) $(NPM_STAMP)
	QT_QPA_PLATFORM=offscreen $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_llvmpipe.py

clean:
	rm -rf $(VENV) $(NPM_TOOLS) build src/*.egg-info
