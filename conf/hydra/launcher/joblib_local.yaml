# Parallel jobs on this machine: python -m sbrl -m experiment=... hydra/launcher=joblib_local
# (equivalent to hydra/launcher=joblib hydra.launcher.n_jobs=-1). Workers are processes
# (loky); each opens its own MLflow client on the shared SQLite store.
defaults:
  - joblib
n_jobs: -1
