# sbrl — reproduce Lee (2017), Sparse Bayesian Reinforcement Learning.
#   make setup                  the virtual environment (.venv) with every extra
#   make test                   the test suite (smoke profile; what CI runs)
#   make reproduce-fig-3.1      one figure: its sweep (arms x seeds, parallel), then its report
#   make reproduce-fig-3.1 PROFILE=smoke   the same at tiny scale (report in outputs/smoke-reports)
#   make reproduce-all | report | mlflow-ui | bench | clean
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

.PHONY: setup test reproduce-all report mlflow-ui bench clean clean-runs

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	@echo "make setup: creating $(VENV) and installing sbrl with its extras (quiet; a few minutes on a fresh machine)"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[dev,bench,box2d,cluster]"
	touch $@

test: setup
	$(PY) -m pytest -q

# make reproduce-fig-4.3 → the fig_4_3 sweep, then the fig-4.3 report.
reproduce-%: setup
	$(SWEEP) experiment=$(call experiment_of,$*)
	$(PY) -m sbrl.report $* --profile $(PROFILE)

# Figures that analyse trained agents need the figure that trains them (already FINISHED
# jobs are skipped, so this costs nothing when it has run).
reproduce-fig-4.4 reproduce-fig-4.8 reproduce-fig-4.9 reproduce-table-4.1: reproduce-fig-4.3
reproduce-fig-4.7: reproduce-fig-4.6
reproduce-fig-5.6: reproduce-fig-5.5

reproduce-all: $(addprefix reproduce-,$(FIGURES))

# Paper reports go to reports/ (a figure without paper runs keeps its committed report),
# smoke reports (PROFILE=smoke) to outputs/smoke-reports/; the index (README.md, overview.png)
# is then rewritten from every figure's claims.csv.
report: setup
	$(PY) -m sbrl.report --all --index --profile $(PROFILE)

# The MLflow UI on the local store, bound to this machine only.
mlflow-ui: setup
	@echo "MLflow UI on http://127.0.0.1:$(PORT): switch the sidebar from GenAI to Model training for the runs tables"
	@echo "  (or open http://127.0.0.1:$(PORT)/#/experiments/<id>/runs?workflowType=machine_learning); job runs only: tags.sbrl.kind = 'job'"
	$(VENV)/bin/mlflow ui --backend-store-uri "$${MLFLOW_TRACKING_URI:-sqlite:///$(CURDIR)/mlflow.db}" \
		--host 127.0.0.1 --port $(PORT)

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# Generated files only; the runs (mlflow.db, mlartifacts/) stay: `make clean-runs` deletes them.
clean:
	rm -rf outputs .pytest_cache build *.egg-info
	find . -name __pycache__ -type d -prune -not -path './$(VENV)/*' -exec rm -rf {} +

clean-runs:
	rm -rf mlflow.db mlartifacts
