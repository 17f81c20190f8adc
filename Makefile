# dostudy: two entry points, `make book` and `make test` (see README.md).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: book test env lint bench clean study viewer book-html book-check nbval mutate portability \
	nbval-second-kernel lmi-accuracy mutate-newest

JB := $(VENV)/bin/jupyter-book
CHROMIUM := /usr/bin/chromium

env: $(STAMP)

# (Re)create the environment when it is missing or environment.txt changed.
$(STAMP): environment.txt pyproject.toml
	@echo "==> creating $(VENV) from environment.txt"
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	@touch $(STAMP)

test: $(STAMP) $(CHROMIUM)
	@echo "==> lint"
	$(VENV)/bin/ruff check .
	@# nbval first: executing the notebooks writes book/recordings/*.rrd, which
	@# tests/test_study_recordings.py then reads back and checks against the library
	@$(MAKE) --no-print-directory nbval
	@$(MAKE) --no-print-directory nbval-second-kernel
	@echo "==> unit and property tests"
	HYPOTHESIS_PROFILE=ci DOSTUDY_REQUIRE_BROWSER=1 $(PY) -m pytest -q tests
	@echo "==> doctests (the Examples section of every public entry point)"
	$(PY) -m pytest -q -p no:cacheprovider --doctest-modules dostudy
	@$(MAKE) --no-print-directory book-html book-check

# The committed notebooks re-run and compared to their stored outputs (sanitized).
nbval: $(STAMP)
	@echo "==> notebooks: nbval against the committed outputs"
	$(PY) -m pytest -q -p no:cacheprovider --nbval notebooks/ --nbval-sanitize-with tools/nbval_sanitize.cfg

# Portability: the committed outputs must come out the same under another OpenBLAS kernel (it
# rounds as another CPU would). `test` runs the notebooks of the synthesis, the discrete designs and
# the HDD fronts (02, 03, 07, 08, 10) under Sandybridge (09 too when run by hand: it passed on
# 2026-12-24, 69 cells, but takes 23 min under that kernel, which would put CI near its time
# limit); `portability` runs every notebook and the README's design
# commands under every kernel this CPU supports.
SECOND_KERNEL ?= Sandybridge
SECOND_KERNEL_NOTEBOOKS ?= 02_framework.ipynb 03_allpass_inverse.ipynb 07_sampled_servo.ipynb 08_nss_benchmark.ipynb \
	10_hdd_fronts.ipynb
nbval-second-kernel: $(STAMP)
	@echo "==> notebooks under OPENBLAS_CORETYPE=$(SECOND_KERNEL): $(SECOND_KERNEL_NOTEBOOKS)"
	$(PY) tools/portability.py --kernels $(SECOND_KERNEL) --notebooks --only $(SECOND_KERNEL_NOTEBOOKS)

portability: $(STAMP)
	$(PY) tools/portability.py

# Accuracy targets of the LMI route near singular optima (they move with the BLAS kernel; see
# pyproject.toml's lmi_accuracy marker): a measurement, not part of `test`.
lmi-accuracy: $(STAMP)
	$(PY) -m pytest -q -p no:cacheprovider -m lmi_accuracy tests

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(PY) benchmarks/synthesis_bench.py

# Mutation testing of the core modules (not part of `test` / CI; configured in pyproject.toml
# [tool.mutmut]), one worker so that a core stays free. MUTATE_SAMPLE picks a reproducible sample
# (default: all mutants; K = every K-th mutant of each file; 'GLOB=K,...' per file, see
# benchmarks/mutation_summary.py), MUTANTS='dostudy.lti.*' narrows it to a glob of mutant names.
# Only mutants without a result are run (delete mutants/ for a fresh run). The summary goes to
# data/benchmarks/$(MUTATE_STEM).{csv,md}; survivor notes: benchmarks/mutation_notes.toml.
# `make mutate-newest`: the sample of the modules added since the first summary (its own
# summary, data/benchmarks/mutation_newest.{csv,md}).
MUTATE_SAMPLE ?= 1
MUTATE_OFFSET ?= 0
MUTANTS ?=
MUTATE_STEM ?= mutation
NEWEST_SAMPLE := dostudy/synthesis/hinfsyn.py=120,dostudy/synthesis/riccati*.py=120,dostudy/synthesis/lmi/discrete.py=120,dostudy/synthesis/lmi/ipm.py=120,dostudy/lti/discrete.py=80,dostudy/lti/sampling.py=80,dostudy/io/export.py=80,dostudy/studies/nss/*=240,dostudy/app/*=240
MUTATE_SUMMARY = $(PY) benchmarks/mutation_summary.py
mutate: $(STAMP)
	$(MUTATE_SUMMARY) generate
	@start=$$(date +%s); wall=""; \
	names=$$($(MUTATE_SUMMARY) sample '$(MUTATE_SAMPLE)' --offset $(MUTATE_OFFSET) --only '$(MUTANTS)' --pending); \
	if [ -n "$$names" ] || [ '$(MUTATE_SAMPLE)' = 1 ]; then \
	  echo "==> mutmut run --max-children 1 ($$(echo $$names | wc -w) named mutants; 0 = all pending)"; \
	  HYPOTHESIS_PROFILE=ci $(VENV)/bin/mutmut run --max-children 1 $$names; \
	  wall="--wall-seconds $$(( $$(date +%s) - start ))"; \
	else echo "==> every sampled mutant has a result"; fi; \
	$(MUTATE_SUMMARY) summary --sample '$(MUTATE_SAMPLE)' --offset $(MUTATE_OFFSET) --only '$(MUTANTS)' $$wall \
	  --stem $(MUTATE_STEM) \
	  --command "make mutate MUTATE_SAMPLE='$(MUTATE_SAMPLE)' MUTATE_OFFSET=$(MUTATE_OFFSET) MUTANTS='$(MUTANTS)' MUTATE_STEM=$(MUTATE_STEM)"

mutate-newest: $(STAMP)
	@$(MAKE) --no-print-directory mutate MUTATE_SAMPLE='$(NEWEST_SAMPLE)' MUTATE_STEM=mutation_newest

# Run the study, then render it: env -> notebooks (in _toc.yml order, in place, writing
# book/recordings/*.rrd) -> staged Rerun viewer -> jupyter-book build with zero warnings.
book: $(STAMP)
	@$(MAKE) --no-print-directory study book-html
	@echo "==> open book/_build/html/index.html; the embedded viewers need http:"
	@echo "    $(PY) -m http.server --bind 127.0.0.1 --directory book/_build/html 8000"
	@echo "    a recording in a local viewer: $(VENV)/bin/rerun book/recordings/<name>.rrd --web-viewer"

study: $(STAMP)
	@echo "==> study: executing the notebooks"
	$(PY) tools/run_study.py

viewer: $(STAMP)
	$(PY) tools/stage_viewer.py

# Render only (from the committed notebook outputs and the recordings on disk).
book-html: $(STAMP) viewer
	@# block-diagram SVGs, notebook thumbnails and the landing page's generated includes
	$(PY) tools/thumbnails.py
	@echo "==> book: jupyter-book build -W -n --keep-going book"
	$(JB) build -W -n --keep-going book

$(CHROMIUM):
	@echo "==> installing Debian chromium for the headless book check"
	apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium

book-check: $(STAMP) $(CHROMIUM)
	@echo "==> book: headless Chromium check of every page"
	$(PY) tools/check_book.py

clean:
	rm -rf book/_build book/_extra .pytest_cache
