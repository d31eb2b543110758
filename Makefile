# The two commands of the README: `make demo` renders, `make test` tests.
# Each makes its own virtual environment in .venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: demo test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed-core: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

# The tests also check written glTF files with the Khronos validator (npm).
VALIDATOR := gltf-validator@2.0.0-dev.3.10

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,convert]"
	mkdir -p $(VENV)/gltf-validator
	cd $(VENV)/gltf-validator && npm install --silent --no-audit --no-fund $(VALIDATOR)
	touch $@ $(VENV)/.installed-core

demo: $(VENV)/.installed-core
	mkdir -p $(OUT)
	$(BIN)/demoengine info
	$(BIN)/demoengine render check -o $(OUT)/check.png --size 512x512

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-test
	$(BIN)/python bench/gpu_layer.py
	$(BIN)/python bench/scene_overhead.py
	$(BIN)/python bench/gltf_load.py
	$(BIN)/python bench/subdivision.py

clean:
	rm -rf $(VENV) $(OUT)
