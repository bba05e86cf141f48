# Fresh machine: `make run` (the main job) and `make test` (the whole suite).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test

.PHONY: run test bench lint clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(TEST_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[test]'
	# MAVProxy is GPLv3: used only as an external program (mavproxy.py) in tests, never imported.
	$(BIN)/pip install --quiet --no-deps mavproxy pyserial
	touch $@ $(STAMP)

# The main job: the full loop, the drones as two spawned MAVLink vehicles on UDP loopback
# (docs/loopback.md). RUN_ARGS="--no-mavlink" moves them in-process instead.
RUN_ARGS ?= --case 1 --spread moderate --surveillance uncertainty --suppression ldm
run: $(STAMP)
	$(BIN)/wildfire-gcs run $(RUN_ARGS)

# The advisory page's tests drive Debian's Chromium through playwright (no browser download);
# the replay's MP4 tests need ffmpeg.
CHROMIUM := /usr/bin/chromium
FFMPEG := /usr/bin/ffmpeg
$(CHROMIUM):
	apt-get install -y --no-install-recommends chromium || \
		(apt-get update && apt-get install -y --no-install-recommends chromium)
$(FFMPEG):
	apt-get install -y --no-install-recommends ffmpeg || \
		(apt-get update && apt-get install -y --no-install-recommends ffmpeg)

test: $(TEST_STAMP) | $(CHROMIUM) $(FFMPEG)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest $(PYTEST_ARGS)

bench: $(TEST_STAMP)
	$(BIN)/python -m benchmarks $(BENCH_ARGS)

lint: $(TEST_STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info
