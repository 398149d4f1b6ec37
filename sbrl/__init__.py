"""sbrl — Sparse Bayesian Reinforcement Learning.

An open, checked reproduction of Minwoo Lee's 2017 dissertation *Sparse Bayesian
Reinforcement Learning* (Colorado State University): relevance vector machines as the
function approximators of reinforcement learning.

Subpackages: ``sbrl.kernels`` and ``sbrl.fa`` (function approximators), ``sbrl.envs``
(gymnasium environments), ``sbrl.agents`` (learning loops), ``sbrl.app`` (the Hydra entry
point, ``python -m sbrl``), ``sbrl.tracking`` (MLflow) and ``sbrl.report`` (figures and
claims rendered from MLflow).

Library and harness. ``pip install .`` (a wheel) installs the library: the ``sbrl``
package only, whose estimators, kernels, environments and agents import and run anywhere.
The experiment harness — Hydra's config tree ``conf/``, the figures' modules
``experiments/``, the committed ``reports/`` and the default MLflow store ``mlflow.db`` —
lives in the repository and runs from a checkout (``make setup`` installs sbrl editable
into ``.venv``): an installed sbrl's ``python -m sbrl`` and ``python -m sbrl.report`` say
so in one line and exit with status 2 (:func:`require_checkout`). Packaging the configs
and experiments inside sbrl's namespace (Hydra's ``pkg://`` search path) was not chosen:
the experiment modules are named ``experiments.<figure>`` in every stored run's config
(renaming them would make every stored run a different job), and the harness writes beside
itself (``mlflow.db``, ``outputs/``, ``reports/``), which has no place in site-packages.

In a checkout, importing sbrl puts the checkout's root on ``sys.path`` (after everything
already there), so that ``experiments`` is imported from it in every process — the
command, joblib workers, SLURM jobs, the tests — whatever way sbrl was installed.
"""

import sys
from pathlib import Path

__version__ = "0.1.0"

#: The repository root (where ``conf/``, ``experiments/`` and ``reports/`` live) when sbrl
#: runs from a checkout; for an installed sbrl, the directory it is installed in.
REPO_ROOT = Path(__file__).resolve().parent.parent

#: Whether this sbrl runs from a checkout: the harness (``conf/``, ``experiments/``) is
#: beside the package. False for sbrl installed from a wheel (the library only).
FROM_CHECKOUT = (REPO_ROOT / "conf" / "config.yaml").is_file() and (REPO_ROOT / "experiments" / "__init__.py").is_file()

if FROM_CHECKOUT and str(REPO_ROOT) not in sys.path:
    sys.path.append(str(REPO_ROOT))


def require_checkout(prog: str) -> None:
    """The harness's commands (``prog``: ``sbrl``, ``sbrl.report``) run from a checkout:
    outside one, one line on stderr that says so and how to get one, and exit status 2."""
    if not FROM_CHECKOUT:
        print(f"{prog}: error: the experiment harness (python -m sbrl, python -m sbrl.report) runs from a "
              f"checkout of the sbrl repository, not from the library installed in {REPO_ROOT}: clone the "
              f"repository and run `make setup` in it", file=sys.stderr)
        raise SystemExit(2)
