# The jobs' logging. The console shows one line per job start / finish / skip / failure
# (logger sbrl.progress) and warnings; in a sweep whose stderr is a terminal, a status line
# under them (jobs done of N, running, ETA). Every INFO line (per-minibatch / per-episode
# detail of experiments/ and sbrl/agents/) goes to the job's log file only (its numbers
# are the run's MLflow metrics); SBRL_VERBOSE=1 shows it on the console too. See
# sbrl/progress.py.
version: 1
formatters:
  simple:
    format: "[%(asctime)s][%(name)s][%(levelname)s] %(message)s"
    datefmt: "%H:%M:%S"
  console:
    (): sbrl.progress.ConsoleFormatter
filters:
  console:
    (): sbrl.progress.ConsoleFilter
handlers:
  console:
    class: sbrl.progress.ConsoleHandler
    formatter: console
    filters: [console]
    stream: ext://sys.stdout
  file:
    class: logging.FileHandler
    formatter: simple
    filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
root:
  level: INFO
  handlers: [console, file]
loggers:
  mlflow: {level: WARNING}
  alembic: {level: WARNING}
  numba: {level: WARNING}
disable_existing_loggers: false
