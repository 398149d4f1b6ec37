# SLURM through hydra-submitit-launcher (pip install -e '.[cluster]'):
#   python -m sbrl -m experiment=fig_4_3 hydra/launcher=slurm hydra.launcher.partition=<p>
# Point MLFLOW_TRACKING_URI at a shared tracking server (or a database on a shared file
# system) so that the cluster's jobs all log to one store.
defaults:
  - submitit_slurm
timeout_min: 240
cpus_per_task: 1
mem_gb: 4
nodes: 1
tasks_per_node: 1
array_parallelism: 64
