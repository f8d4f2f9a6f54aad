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
	$(PY) -m treadsim mesh studies/scenes/block1.toml -o $(DEMO) --format msh,xdmf,vtu,png
	@echo "demo results are in $(DEMO)/"

test: $(STAMP)
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) results .pytest_cache
