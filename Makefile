# The README's two commands are `make run` and `make test`; both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint bench figures docs reports reports-all clean node-mcap

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,cluster,sim]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/uvs run $(SPEC)

# The TypeScript reference reader for the log test; skipped (with a reason) where node is absent.
NODE_STAMP := .node/.installed
$(NODE_STAMP): Makefile
	@if command -v npm >/dev/null 2>&1; then \
	  npm install --silent --no-audit --no-fund --prefix .node @mcap/core@2 @mcap/support@1 \
	    @foxglove/schemas@2 ajv@8 \
	    && touch $(NODE_STAMP) || echo "note: npm install of @mcap/core or @foxglove/schemas failed; their tests will skip"; \
	else echo "note: no npm here; the @mcap/core and Foxglove schema tests will skip"; fi

node-mcap: $(NODE_STAMP)

# Two workers (xdist) that steal work, so a long test does not end the run alone; bytecode
# cached even where the environment says not to (PYTHONDONTWRITEBYTECODE): every worker and
# every command a test starts would compile uvs and rewrite the tests again.
# uvs's and the tests' bytecode compiled once first (0.5 s): from a fresh clone the two workers
# and every command a test starts compiled the same modules again, pytest 69 s against 60 s.
test: $(STAMP)
	-@$(MAKE) --no-print-directory node-mcap
	$(BIN)/python -m compileall -q -j 0 uvs tests benchmarks tools
	PYTHONDONTWRITEBYTECODE= MPLBACKEND=Agg $(BIN)/python -m pytest -n auto --dist worksteal

lint: $(STAMP)
	$(BIN)/ruff check uvs tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/servo_methods.py

# the documentation site (docs/, mkdocs.yml) into build/site; a broken link or page fails
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

# The tables of docs/reports measured again with the commands they name; a difference fails.
# reports (in .ci/run): those whose specs or script changed since they were written, then a
# rotating sample, within 360 s of recorded measuring time. reports-all: every one (hours of
# CPU), to run whenever a change moves measured behaviour.
reports: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python tools/reports.py --check --budget 360

reports-all: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python tools/reports.py --check

# docs/figures/*.png from the shipped specs (seeded; each under 200 kB)

figures: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python tools/figures.py

clean:
	rm -rf $(VENV) build *.egg-info
