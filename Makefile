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

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@ $(VENV)/.installed-core

demo: $(VENV)/.installed-core
	mkdir -p $(OUT)
	$(BIN)/demoengine info
	$(BIN)/demoengine render check -o $(OUT)/check.png --size 512x512

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-core
	$(BIN)/python bench/gpu_layer.py

clean:
	rm -rf $(VENV) $(OUT)
