# tunnelqp: `make demo` and `make test` each create .venv when missing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/tunnelqp run corridor --out out/corridor --gif

# pytest exits 5 when it collects no test: that is a failure with its own message, not a pass.
test: $(STAMP)
	$(VENV)/bin/ruff check tunnelqp tests scripts
	@$(PY) -m pytest -q; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; \
	exit $$rc

bench: $(STAMP)
	$(PY) scripts/bench_workspace.py
	$(PY) scripts/bench_path.py
	$(PY) scripts/bench_mpc.py
	$(PY) scripts/bench_step.py

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
