# Hydra's default job logging with a shorter console format: one INFO line per
# minibatch/episode summary, the full log in the job's output directory.
version: 1
formatters:
  simple:
    format: "[%(asctime)s][%(name)s][%(levelname)s] %(message)s"
    datefmt: "%H:%M:%S"
handlers:
  console:
    class: logging.StreamHandler
    formatter: simple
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
