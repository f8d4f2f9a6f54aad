# Two commands for a newcomer: `make demo` and `make test`. Both create .venv when needed.
VENV    ?= .venv
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.treadsim-installed
DEMO    ?= results/demo
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: demo test test-slow venv clean

venv: $(STAMP)

$(STAMP): pyproject.toml tools/bootstrap
	@tools/bootstrap $(VENV)
	@touch $@

demo: $(STAMP)
	$(PY) -m treadsim run studies/scenes/block1.toml -o $(DEMO)/block1
	@echo "demo: Block1 on glass in glycerol; results (timeseries.csv, summary.json, PNG plots) are in $(DEMO)/block1/"

test: $(STAMP)
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) results .pytest_cache
