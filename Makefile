# kinelab — the two commands a new user needs are `make demo` and `make test`.
# Both create .venv on first use and install kinelab with its notebook and test extras.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.kinelab-installed
SAMPLE := data_samples/dancer_30s.c3d
OUT    ?= out/demo

VIEWER := kinelab/viz/static/viewer.js
VIEWER_SOURCES := $(wildcard js/src/*.js) js/package.json js/package-lock.json

.PHONY: help install viewer demo test test-js lint format samples bench bench-quick fuzz docs docs-clean cite-check clean

help:
	@echo "make demo     set up .venv and run kinelab on the bundled sample (outputs in $(OUT))"
	@echo "make test     set up .venv and run the whole test suite (lint, unit, real data, notebooks)"
	@echo "make viewer   build the WebGL viewer bundle (npm ci + esbuild in js/)"
	@echo "make lint     ruff check + format check, mypy type check of the package"
	@echo "make samples  regenerate data_samples/ (byte-for-byte reproducible)"
	@echo "make bench    speed, memory and accuracy benchmarks (ratios against same-run baselines)"
	@echo "make bench-quick  the same on short recordings only (1 min), a few minutes in all"
	@echo "make fuzz     fuzz every reader for FUZZ_MINUTES (default 5); failures kept in tests/"
	@echo "make docs     build the documentation site offline into docs/_build/html (warnings are errors)"
	@echo "make cite-check  validate CITATION.cff with cffconvert (installed in its own environment)"

# The WebGL viewer: npm packages pinned in js/package-lock.json, bundled by esbuild into one ES
# module shipped inside the Python package (package-data; gitignored, rebuilt when js/ changes).
$(VIEWER): $(VIEWER_SOURCES)
	@command -v npm >/dev/null 2>&1 || { echo "make: npm is needed to build the viewer (apt-get install nodejs npm)" >&2; exit 1; }
	cd js && npm ci --no-audit --no-fund --loglevel=error && npm run --silent build
	@touch $@

viewer: $(VIEWER)

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 10) else "kinelab needs Python >= 3.10")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[notebook,test]"
	@touch $(STAMP)

install: $(STAMP) $(VIEWER)

demo: $(STAMP) $(VIEWER)
	$(BIN)/kinelab info $(SAMPLE)
	$(BIN)/kinelab segment $(SAMPLE) --out $(OUT) --figures
	@echo "kinelab demo outputs are in $(abspath $(OUT))"

test: $(STAMP) $(VIEWER) lint test-js
	$(BIN)/python -m pytest

# Unit tests of the viewer's pure functions (node's own test runner, no browser).
test-js: $(VIEWER)
	cd js && node --test test/

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy kinelab

format: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

samples: $(STAMP)
	$(BIN)/python data_samples/make_samples.py

# Benchmarks print ratios against baselines measured in the same run; they generate their
# data (benchmarks/_data, gitignored) and never pass or fail on absolute times.
BENCH_MINUTES ?= 1 10 60
BENCH_DECOMPOSE ?=
bench: $(STAMP) $(VIEWER)
	$(BIN)/python benchmarks/bench_import.py
	$(BIN)/python benchmarks/bench_load.py --minutes $(BENCH_MINUTES)
	$(BIN)/python benchmarks/bench_segment.py --minutes $(BENCH_MINUTES) --repeats 5
	$(BIN)/python benchmarks/bench_figures.py
	$(BIN)/python benchmarks/bench_frame_update.py
	$(BIN)/python benchmarks/bench_viewer_payload.py --minutes $(BENCH_MINUTES)
	$(BIN)/python benchmarks/bench_viewer_fps.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_accuracy.py
	$(BIN)/python benchmarks/bench_decompose.py $(BENCH_DECOMPOSE)
	$(BIN)/python benchmarks/bench_online.py --minutes $(BENCH_MINUTES)
	$(BIN)/python benchmarks/summary.py

bench-quick: $(STAMP)
	$(MAKE) bench BENCH_MINUTES=1 BENCH_DECOMPOSE=--quick

# A longer fuzz run than the bounded one in `make test`; any input that breaks a promise is
# saved under tests/robustness/regressions/ and replayed by the test suite from then on.
FUZZ_MINUTES ?= 5
fuzz: $(STAMP)
	$(BIN)/python fuzz/run.py --minutes $(FUZZ_MINUTES)

# The documentation site: Sphinx + MyST-NB + PyData theme (the `docs` extra), built offline with
# warnings as errors; the notebooks are executed on the short sample while it builds. Then the
# site's own tests (internal links, every public function has a page, it opens in Chromium).
DOCS_STAMP := $(VENV)/.kinelab-docs-installed
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[notebook,test,docs]"
	@touch $(DOCS_STAMP)

docs: $(DOCS_STAMP) $(VIEWER)
	$(BIN)/python -m sphinx -b html -W --keep-going -n -q docs docs/_build/html
	KINELAB_DOCS_BUILT=1 $(BIN)/python -m pytest -q -p no:cacheprovider tests/test_docs_site.py

docs-clean:
	rm -rf docs/_build docs/_generated

# cffconvert pins jsonschema < 4, which the Jupyter stack cannot share: it gets a venv of its own.
CFF_TOOL := $(VENV)/tools/cffconvert
cite-check: $(STAMP)
	test -x $(CFF_TOOL)/bin/cffconvert || ( $(PYTHON) -m venv $(CFF_TOOL) && \
		$(CFF_TOOL)/bin/python -m pip install --quiet cffconvert==2.0.0 )
	$(CFF_TOOL)/bin/cffconvert --validate -i CITATION.cff

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache .mypy_cache .hypothesis js/node_modules $(VIEWER) docs/_build docs/_generated
