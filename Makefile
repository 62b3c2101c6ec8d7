# LinePose: the two user commands are
#   make demo   set up .venv, build the extension, solve the shipped sample (and bake its texture), print paths
#   make test   set up .venv, run ruff and the whole test suite (tests/)
# Set-up is automatic: a .venv with the pinned requirements (Python 3.11, as the bpy wheel needs).
# PYTHON=/path/to/python3.11 picks the interpreter used to create .venv.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    := out
SAMPLE := examples/sample

.PHONY: demo test setup build clean

demo: $(VENV)/.installed
	$(PY) tools/build_extension.py
	@mkdir -p $(OUT)
	$(PY) examples/solve_camera.py --blend $(SAMPLE)/building.blend --photo $(SAMPLE)/photo.jpg \
		--pairs $(SAMPLE)/photo_pairs.json --pack-image --save $(OUT)/sample_camera.blend
	@if [ -f examples/texture_from_photo.py ]; then \
		$(PY) examples/texture_from_photo.py --blend $(SAMPLE)/building.blend \
			--out-image $(OUT)/sample_texture.png --save $(OUT)/sample_textured.blend; \
	fi
	@echo
	@echo "LinePose demo output:"
	@echo "  extension zip:        $(CURDIR)/$$(ls dist/linepose-*.zip)"
	@echo "  solved camera scene:  $(CURDIR)/$(OUT)/sample_camera.blend"
	@if [ -f $(OUT)/sample_textured.blend ]; then \
		echo "  textured scene:       $(CURDIR)/$(OUT)/sample_textured.blend"; \
		echo "  baked texture:        $(CURDIR)/$(OUT)/sample_texture.png"; fi

test: $(VENV)/.installed
	$(PY) -m ruff check .
	$(PY) -m pytest tests/

setup: $(VENV)/.installed

build: $(VENV)/.installed
	$(PY) tools/build_extension.py

$(VENV)/.installed: requirements.txt
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null || \
		{ echo "LinePose needs Python 3.11 (the bpy wheel's version): install it or run make PYTHON=/path/to/python3.11" >&2; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -r requirements.txt
	@touch $@

clean:
	rm -rf dist $(OUT) .pytest_cache .ruff_cache
