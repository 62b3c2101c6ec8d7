# LinePose: the two user commands are
#   make demo   build the extension, solve the shipped sample (and bake its texture), check that the .blend files
#               open in the oldest Blender the manifest claims, print paths
#   make test   set up .venv, run ruff and the whole test suite (tests/)
# Set-up is automatic: .venv with the pinned requirements.txt (Python 3.11, bpy 5.0), and for the demo the venv
# of the oldest claimed Blender (.venvs/bpy-4.2: Python 3.11, bpy 4.2), so its files open in every Blender from
# 4.2 on. PYTHON=/path/to/python3.11 picks the interpreter of .venv (and of the 3.11 venvs in .venvs/);
# PYTHON311= / PYTHON313= pick those of .venvs/.
#
#   make test-matrix   the whole suite under every Blender line the manifest claims (requirements/bpy-*.txt),
#                      each in its own cached venv .venvs/bpy-<line>; MATRIX="4.2 5.2" runs a subset
#                      (see .ci/test-matrix)

ifeq ($(origin PYTHON),command line)
PYTHON311 ?= $(PYTHON)
endif
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    := out
SAMPLE := examples/sample
# The oldest Blender line the manifest claims (blender_version_min = "4.2.0" -> 4.2): it writes the demo's files.
DEMO_LINE := $(shell sed -n 's/^blender_version_min *= *"\([0-9]*\.[0-9]*\).*/\1/p' blender_manifest.toml)
DEMO_PY   := .venvs/bpy-$(DEMO_LINE)/bin/python
MATRIX_ENV = PYTHON311="$(PYTHON311)" PYTHON313="$(PYTHON313)"

.PHONY: demo demo-venv test test-matrix setup build clean

demo: demo-venv
	$(DEMO_PY) tools/build_extension.py
	@mkdir -p $(OUT)
	$(DEMO_PY) examples/solve_camera.py --blend $(SAMPLE)/building.blend --photo $(SAMPLE)/photo.jpg \
		--pairs $(SAMPLE)/photo_pairs.json --pack-image --save $(OUT)/sample_camera.blend
	$(DEMO_PY) examples/texture_from_photo.py --blend $(SAMPLE)/building.blend \
		--out-image $(OUT)/sample_texture.png --save $(OUT)/sample_textured.blend
	$(DEMO_PY) tools/check_blend_files.py $(OUT)/sample_camera.blend --camera
	$(DEMO_PY) tools/check_blend_files.py $(OUT)/sample_textured.blend --camera --baked Building
	@echo
	@echo "LinePose demo output (written by Blender $(DEMO_LINE), the oldest the extension supports):"
	@echo "  extension zip:        $(CURDIR)/$$(ls dist/linepose-*.zip)"
	@echo "  solved camera scene:  $(CURDIR)/$(OUT)/sample_camera.blend"
	@echo "  textured scene:       $(CURDIR)/$(OUT)/sample_textured.blend"
	@echo "  baked texture:        $(CURDIR)/$(OUT)/sample_texture.png"

demo-venv:
	@$(MATRIX_ENV) bash .ci/test-matrix --venv $(DEMO_LINE) >/dev/null

test: $(VENV)/.installed
	$(PY) -m ruff check .
	$(PY) -m pytest tests/

test-matrix:
	@$(MATRIX_ENV) MATRIX="$(MATRIX)" bash .ci/test-matrix

setup: $(VENV)/.installed

build: $(VENV)/.installed
	$(PY) tools/build_extension.py

$(VENV)/.installed: requirements.txt requirements/tools.txt
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null || \
		{ echo "LinePose needs Python 3.11 (the bpy wheel's version): install it or run make PYTHON=/path/to/python3.11" >&2; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -r requirements.txt
	@touch $@

clean:
	rm -rf dist $(OUT) .pytest_cache .ruff_cache
