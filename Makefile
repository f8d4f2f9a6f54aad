# Two commands for a newcomer: `make demo` and `make test` (the whole suite, CI's command);
# `make check` is the fast part (no mpi, no slow tests). All create .venv when needed.
VENV    ?= .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.treadsim-installed
DEMO    ?= results/demo
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: demo test check venv clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt tools/bootstrap
	@tools/bootstrap $(VENV)
	@touch $@

demo: $(STAMP)
	$(PY) -m treadsim run studies/scenes/block1.toml -o $(DEMO)/block1
	$(PY) -m treadsim study studies/hierarchy.toml -o $(DEMO)/hierarchy --resume
	$(PY) -m treadsim study studies/demo_sliding.toml -o $(DEMO)/sliding --resume
	@echo "demo: Block1 on glass in glycerol: $(DEMO)/block1/ (timeseries.csv, summary.json, PNG plots)"
	@echo "demo: channel hierarchy sweep: table $(DEMO)/hierarchy/report.md, plot $(DEMO)/hierarchy/histories.png"
	@echo "demo: friction against sliding distance, Block1 and Block4 in glycerol after 10 s: plot $(DEMO)/sliding/friction.png, table $(DEMO)/sliding/report.md"

test: $(STAMP)
	$(PY) -m pytest -q

check: $(STAMP)
	$(PY) -m pytest -q -m "not mpi and not slow"

clean:
	rm -rf $(VENV) results .pytest_cache
