# The two commands of the README: `make demo` renders, `make test` tests.
# Each makes its own virtual environment in .venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: demo video test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed-core: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

# The tests also check written glTF files with the Khronos validator (npm).
VALIDATOR := gltf-validator@2.0.0-dev.3.10

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,convert,video,fast,hdr,bake,viewer,farm,usd,compression]"
	mkdir -p $(VENV)/gltf-validator
	cd $(VENV)/gltf-validator && npm install --silent --no-audit --no-fund $(VALIDATOR)
	touch $@ $(VENV)/.installed-core

demo: $(VENV)/.installed-core
	mkdir -p $(OUT)
	$(BIN)/demoengine info
	$(BIN)/demoengine render check -o $(OUT)/check.png --size 512x512
	for t in 1.25 3.75 6.25 8.75; do \
		$(BIN)/demoengine render toys --time $$t -o $(OUT)/toys-$$t.png --size 960x540 || exit 1; \
	done
	for t in 1.8 4.2 6.3; do \
		$(BIN)/demoengine render dawn --time $$t -o $(OUT)/dawn-$$t.png --size 960x540 || exit 1; \
	done
	$(BIN)/demoengine render dawn --time 1.8 --option skin=modern -o $(OUT)/dawn-modern-1.8.png --size 960x540
	for t in 0.5 5.5 9.0; do \
		$(BIN)/demoengine render ogre --time $$t --option wireframe=inset -o $(OUT)/ogre-$$t.png --size 960x540 \
			|| exit 1; \
	done
	for t in 0 4 8 12; do \
		$(BIN)/demoengine render timemachine --time $$t -o $(OUT)/timemachine-$$t.png --size 960x540 || exit 1; \
	done
	$(BIN)/python -m demoengine.demos.tentacle $(OUT)/tentacle.glb
	for t in 0.6 2.2; do \
		$(BIN)/demoengine render $(OUT)/tentacle.glb --time $$t -o $(OUT)/tentacle-$$t.png --size 480x480 || exit 1; \
	done

$(VENV)/.installed-video: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[video]"
	touch $@ $(VENV)/.installed-core

# The Toys demo as a 10-second 720p video (the video extra; about 3 minutes on llvmpipe).
video: $(VENV)/.installed-video
	mkdir -p $(OUT)
	$(BIN)/demoengine video toys -o $(OUT)/toys.mp4 --seconds 10 --fps 30 --size 1280x720

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-test
	$(BIN)/python bench/gpu_layer.py
	$(BIN)/python bench/scene_overhead.py
	$(BIN)/python bench/gltf_load.py
	$(BIN)/python bench/subdivision.py
	$(BIN)/python bench/dof_quality.py
	$(BIN)/python bench/skinning.py
	$(BIN)/python bench/deform.py
	$(BIN)/python bench/dawn.py
	$(BIN)/python bench/ao_bake.py

clean:
	rm -rf $(VENV) $(OUT)
