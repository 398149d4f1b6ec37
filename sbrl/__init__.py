"""sbrl — Sparse Bayesian Reinforcement Learning.

An open, checked reproduction of Minwoo Lee's 2017 dissertation *Sparse Bayesian
Reinforcement Learning* (Colorado State University): relevance vector machines as the
function approximators of reinforcement learning.

Subpackages: ``sbrl.kernels`` and ``sbrl.fa`` (function approximators), ``sbrl.envs``
(gymnasium environments), ``sbrl.agents`` (learning loops), ``sbrl.app`` (the Hydra entry
point, ``python -m sbrl``), ``sbrl.tracking`` (MLflow) and ``sbrl.report`` (figures and
claims rendered from MLflow).
"""

from pathlib import Path

__version__ = "0.1.0"

#: The repository root (where ``conf/``, ``experiments/`` and ``reports/`` live).
REPO_ROOT = Path(__file__).resolve().parent.parent
