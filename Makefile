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

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test,bench]'
	touch $(STAMP)

$(NPM_STAMP):
	@if command -v npm >/dev/null 2>&1; then \
		npm install --prefix $(NPM_TOOLS) --no-audit --no-fund --silent $(GLTF_VALIDATOR) && touch $@ \
		|| echo "make: npm could not install $(GLTF_VALIDATOR); the glTF validator test will be skipped"; \
	else echo "make: npm not found; the glTF validator test will be skipped"; fi

run: $(STAMP)
	$(BIN)/shadelab

test: $(STAMP) $(NPM_STAMP)
	QT_QPA_PLATFORM=offscreen $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_llvmpipe.py

clean:
	rm -rf $(VENV) $(NPM_TOOLS) build src/*.egg-info
