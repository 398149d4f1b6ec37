# sbrl — reproduce Lee (2017), Sparse Bayesian Reinforcement Learning.
# `make help` lists the targets (from the `## ` comments beside them); `make` alone is
# `make setup`.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PROFILE ?= paper
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
PORT   ?= 5000
# Figures in dissertation order (CATALOGUE.md's); each has conf/experiment/<id with _>.yaml.
FIGURES ?= fig-3.1 fig-3.2 fig-3.3 fig-3.4 fig-4.3 fig-4.4 fig-4.6 fig-4.7 table-4.1 fig-4.8 fig-4.9 fig-5.2 fig-5.5 fig-5.6 fig-5.7 fig-6.2 fig-6.3 fig-6.4 box2d-practice fig-6.5 table-6.1

SWEEP = $(PY) -m sbrl -m hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS) profile=$(PROFILE)
experiment_of = $(subst .,_,$(subst -,_,$(1)))

.PHONY: setup help test test-generic-cpu reproduce-all studies report mlflow-ui bench clean clean-runs

setup: $(VENV)/.installed  ## the virtual environment .venv: sbrl editable with every extra (the checkout's harness)

help:  ## this list
	@echo 'usage: make TARGET [PROFILE=paper|smoke] [JOBS=N] [PORT=N]'
	@awk -F':.*## ' '/^[a-z][a-zA-Z0-9.%-]*:.*## / {t = $$1; sub(/%/, (t ~ /^study/ ? "NAME" : "FIGURE"), t); printf "  %-22s %s\n", t, $$2}' $(MAKEFILE_LIST)
	@echo '  FIGURE is one of: $(FIGURES)'
	@echo "  NAME is one of: $$(ls conf/study | sed 's/\.yaml$$//' | tr '\n' ' ')"

$(VENV)/.installed: pyproject.toml
	@echo "make setup: creating $(VENV) and installing sbrl with its extras (quiet; a few minutes on a fresh machine)"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[dev,bench,box2d,cluster]"
	touch $@

# The suite, then its numerical tests once more as another CPU would run them: numba
# compiling for a generic x86-64/aarch64 CPU (no FMA, no AVX) and numpy's optional SIMD loops
# off, so that a test that holds only for this CPU's exp or fused multiply-adds fails here.
NUMERIC_TESTS = tests/test_kernels.py tests/test_online_rvm.py tests/test_rvm.py tests/test_scg.py \
	tests/test_action_search.py tests/test_svr.py
test: setup  ## the test suite (smoke profile; what CI runs), then its numerical tests for a generic CPU
	$(PY) -m pytest -q
	$(MAKE) --no-print-directory test-generic-cpu

test-generic-cpu: setup  ## the numerical tests as another CPU runs them (numba generic, numpy SIMD off)
	NUMBA_CPU_NAME=generic NPY_DISABLE_CPU_FEATURES="$$($(PY) -c 'import numpy; core = getattr(numpy, "_core", None) or numpy.core; print(" ".join(core._multiarray_umath.__cpu_dispatch__))')" \
		$(PY) -m pytest -q -p no:cacheprovider $(NUMERIC_TESTS)

# make reproduce-fig-4.3 → the fig_4_3 sweep, then the fig-4.3 report.
reproduce-%: setup  ## reproduce-fig-3.1: one figure's sweep (arms x seeds, JOBS in parallel), then its report
	$(SWEEP) experiment=$(call experiment_of,$*)
	$(PY) -m sbrl.report $* --profile $(PROFILE)

# Figures that analyse trained agents need the figure that trains them (already FINISHED
# jobs are skipped, so this costs nothing when it has run).
reproduce-fig-4.4 reproduce-fig-4.8 reproduce-fig-4.9 reproduce-table-4.1: reproduce-fig-4.3
reproduce-fig-4.7: reproduce-fig-4.6
reproduce-fig-5.6: reproduce-fig-5.5

reproduce-all: $(addprefix reproduce-,$(FIGURES))  ## every figure in dissertation order (PROFILE=smoke: tiny scale)

# make study-fig_6_2_gamma → the study's sweep (conf/study/fig_6_2_gamma.yaml: its grid of an
# unreported setting on its own seeds) and its baselines' sweep, the study rendered alone
# (outputs/studies/<name>/: needs no verdict runs), then its figure's report (Studies section).
study-%: setup  ## study-fig_6_2_gamma: a study's sweep (conf/study/) and baselines, the study alone (outputs/studies/), its figure's report
	$(SWEEP) study=$*
	@base="$$($(PY) -c 'from sbrl.report.studies import baseline_sweep; print(baseline_sweep("$*"))')"; \
		if [ -n "$$base" ]; then echo "$(SWEEP) $$base"; $(SWEEP) $$base; fi
	$(PY) -m sbrl.report.studies $* --profile $(PROFILE)
	$(PY) -m sbrl.report $$($(PY) -c 'from sbrl.report.studies import figure_of; print(figure_of("$*"))') --profile $(PROFILE)

# make studies → every study's pilot runs and baselines, each study rendered alone (paper:
# reports/studies/<name>/, committed; smoke: outputs/studies/), then, at paper scale, the
# derived readings pilot_tuned and rv_calibrated written from the committed results.
STUDIES := $(sort $(basename $(notdir $(wildcard conf/study/*.yaml))))
studies: setup  ## every study (conf/study/) on its pilot seeds, rendered alone (paper: reports/studies/), then the derived readings
	@for s in $(STUDIES); do \
		$(SWEEP) study=$$s || exit 1; \
		base="$$($(PY) -c "from sbrl.report.studies import baseline_sweep; print(baseline_sweep('$$s'))")"; \
		if [ -n "$$base" ]; then $(SWEEP) $$base || exit 1; fi; \
		$(PY) -m sbrl.report.studies $$s --profile $(PROFILE) $(if $(filter paper,$(PROFILE)),--out reports/studies) > /dev/null || exit 1; \
	done
	$(if $(filter paper,$(PROFILE)),$(PY) -m sbrl.report.studies --derive,@echo "smoke studies: outputs/studies/ (the derived readings come from paper results only)")

# Paper reports go to reports/ (a figure without paper runs keeps its committed report),
# smoke reports (PROFILE=smoke) to outputs/smoke-reports/; the index (README.md, overview.png)
# is then rewritten from every figure's claims.csv.
report: setup  ## every figure's report from the store (paper: reports/, smoke: outputs/smoke-reports/), then the index
	$(PY) -m sbrl.report --all --index --profile $(PROFILE)

# The MLflow UI on the local store, bound to this machine only.
mlflow-ui: setup  ## the MLflow UI on the local store, http://127.0.0.1:PORT
	@echo "MLflow UI on http://127.0.0.1:$(PORT): switch the sidebar from GenAI to Model training for the runs tables"
	@echo "  (or open http://127.0.0.1:$(PORT)/#/experiments/<id>/runs?workflowType=machine_learning); job runs only: tags.sbrl.kind = 'job'"
	$(VENV)/bin/mlflow ui --backend-store-uri "$${MLFLOW_TRACKING_URI:-sqlite:///$(CURDIR)/mlflow.db}" \
		--host 127.0.0.1 --port $(PORT)

bench: setup  ## the benchmarks under bench/
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# Generated files only; the runs (mlflow.db, mlartifacts/) stay: `make clean-runs` deletes them.
clean:  ## generated files (outputs/, caches); the runs stay
	rm -rf outputs .pytest_cache build *.egg-info
	find . -name __pycache__ -type d -prune -not -path './$(VENV)/*' -exec rm -rf {} +

clean-runs:  ## delete the local runs (mlflow.db, mlartifacts/)
	rm -rf mlflow.db mlartifacts
