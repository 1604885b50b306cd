# Every target bootstraps .venv from pyproject.toml; nothing needs installing by hand.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCALE  ?= full
JOBS   ?= 2
RUN    := $(BIN)/bodyschema run
# when this make started (epoch seconds), before the venv's bootstrap: `run all` states the
# whole wait in results/run.json, and `bodyschema report` in REPRODUCTION.md and the README
MAKE_START := $(shell date +%s.%N)

.PHONY: venv test figures bench profile list clean-venv
.DEFAULT_GOAL := figures

$(STAMP): pyproject.toml
	@t0=$$(date +%s.%N); \
	$(PYTHON) -m venv $(VENV) && \
	$(BIN)/python -m pip install --quiet --upgrade pip && \
	$(BIN)/python -m pip install --quiet -e '.[test]' && \
	echo "$$(date +%s.%N) $$t0" | awk '{printf "%.1f\n", $$1 - $$2}' > $(VENV)/.bootstrap_s
	touch $(STAMP)

venv: $(STAMP)

## make test: the test suite (what CI runs)
# --dist loadgroup keeps the tests of one xdist_group on one worker: tests/test_registry.py's
# single `run all` of every protocol then runs once, not once per worker
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup --durations=40 tests

## make figures: every registered protocol at SCALE (full by default)
figures: $(STAMP)
	BODYSCHEMA_MAKE_START=$(MAKE_START) $(RUN) all --scale $(SCALE) --jobs $(JOBS)
	$(BIN)/bodyschema report --scale $(SCALE)

## make fig-6.3a, make fig-6.3b, ...: one protocol
fig-%: $(STAMP)
	$(RUN) fig-$* --scale $(SCALE) --jobs $(JOBS)

## make table-6.1, make table-7.1 ... table-7.6: one protocol of a table
table-%: $(STAMP)
	$(RUN) table-$* --scale $(SCALE) --jobs $(JOBS)

## make cmp-fk-6dof: the head-to-head comparison beyond the thesis
cmp-%: $(STAMP)
	$(RUN) cmp-$* --scale $(SCALE) --jobs $(JOBS)

## make bench: speed targets, printed as ratios (never asserted)
bench: $(STAMP)
	$(BIN)/python -m suite.app.bench

## make profile P=fig-6.6a [SCALE=quick] [CELLS=N]: a protocol's cells in-process under
## pyinstrument; the call tree goes to profiles/<P>-<SCALE>.txt and .html
PROFILE_SCALE := $(if $(filter command line,$(origin SCALE)),$(SCALE),quick)
profile: $(STAMP)
	@test -n "$(P)" || { echo "make profile: name a protocol, e.g. make profile P=fig-6.6a [SCALE=quick] [CELLS=20]" >&2; exit 2; }
	$(BIN)/python -m suite.app.profile $(P) --scale $(PROFILE_SCALE) $(if $(CELLS),--cells $(CELLS)) --out profiles

list: $(STAMP)
	$(BIN)/bodyschema list

clean-venv:
	rm -rf $(VENV)
