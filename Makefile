# pfslam — `make report` builds the report and the book from data; `make test` runs the tests.
# Both create .venv from environment/requirements.txt (the one exact environment) on first use.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# The real data (THOR joint recordings, Freiburg logs). Absent data is fine outside CI.
DATA_DIR ?= ../shared/data
export PFSLAM_DATA_DIR := $(if $(wildcard $(DATA_DIR)),$(abspath $(DATA_DIR)),)
# Generated (simulated) data sets: git-ignored, cached by content; chapters find them through
# PFSLAM_SIM_DIR (papermill kernels inherit the environment).
SIM_DIR ?= build/sim
export PFSLAM_SIM_DIR := $(abspath $(SIM_DIR))
DATASETS := data_4 data_0 data_3 data_1 data_2  # the simulated data sets, longest first (the camera sets: images cost more than scans)
# executions at a time (data sets, notebooks): one per core, at most 4; each gets cores/JOBS numba threads
JOBS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
export MPLBACKEND := Agg

.PHONY: all venv test report data clean

all: report

$(VENV)/.stamp: environment/requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check uv==0.13.14
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/uv pip sync --quiet environment/requirements.txt
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/uv pip install --quiet --no-deps -e .
	touch $@

venv: $(VENV)/.stamp

test: venv
	$(PY) -m pytest
	$(VENV)/bin/mypy

# JOBS at a time, longest first (simulate() locks each data set, so chapters can wait on it)
data: venv
	printf '%s\n' $(DATASETS) | xargs -P $(JOBS) -I{} env NUMBA_NUM_THREADS=$$(( $$(nproc) / $(JOBS) > 0 ? $$(nproc) / $(JOBS) : 1 )) $(VENV)/bin/pfslam simulate --dataset {} --out $(SIM_DIR)

report: data

clean:
	rm -rf build book/_build

# --- The book (Jupyter Book 1, offline and self-contained) and the papermill report -------------------
# book/package-lock.json pins the browser scripts (ipywidgets embed manager, MathJax 3); `npm ci`
# installs exactly those, scripts/vendor_book.py copies what the HTML loads into book/_vendor/.
NPM ?= npm
BOOK_NODE := book/node_modules/.package-lock.json
BOOK_VENDOR := book/_vendor/VERSIONS.json

.PHONY: vendor book references clean-book

$(BOOK_NODE): book/package.json book/package-lock.json
	cd book && $(NPM) ci --ignore-scripts --no-audit --no-fund
	touch $@

$(BOOK_VENDOR): $(BOOK_NODE) scripts/vendor_book.py
	$(PY) scripts/vendor_book.py book

vendor: $(BOOK_VENDOR)

# execute every chapter on its defaults (papermill), then build the HTML with execution off, -W
book: venv vendor
	$(PY) -m pfslam.report book --repo $(CURDIR) --jobs $(JOBS)

# ... and every chapter once per report data set, one report page per data set. The driver logs each
# execution's wall and kernel CPU time and keeps them in build/executed/timings.json
report: venv vendor
	$(PY) -m pfslam.report report --repo $(CURDIR) --jobs $(JOBS)

# overwrite tests/references/ with fresh executions: only on purpose, then review and commit them
references: venv
	$(PY) -m pfslam.report references --repo $(CURDIR) --jobs $(JOBS)

# the browser test and the reproduction test use the freshly built book. `make book` keeps the report's
# pages when every report execution is fresh (pfslam.report.driver.report_is_fresh), so `make test`
# right after `make report` tests the whole report and leaves it in place
test: book

clean: clean-book
clean-book:
	rm -rf book/_generated book/_vendor
