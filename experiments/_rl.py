"""What the minibatch RL figures share (chapters 4 and 6): building the agent of an arm
from its config, and the job that trains it with greedy evaluation after every minibatch.

Arms with ``agent.kind: fitted_q`` run :class:`sbrl.agents.fitted_q.FittedQAgent` (RVM-RL,
fRVM-RL, neural fitted Q); arms with ``agent.kind: online`` run the online GPTD agent
(:class:`sbrl.agents.gptd.GPTDAgent`) in chunks of ``samples_per_minibatch`` steps, so that
every arm is evaluated on the same schedule of samples.
"""

from __future__ import annotations

import logging

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from sbrl import heuristics
from sbrl.agents.common import StateActionInputs, fixed_start_states, make_env
from sbrl.seeding import child_seed, rng

log = logging.getLogger(__name__)


def input_bounds(cfg: DictConfig):
    """The state-action bounds of the env: the FA's input normalisation."""
    env = make_env(cfg.env)
    bounds = StateActionInputs(env).bounds_list()
    env.close()
    return bounds


def build_fa(cfg: DictConfig):
    """The arm's FA with its input bounds from the env (unless the config fixes them)."""
    overrides = {}
    if "bounds" in cfg.fa and cfg.fa.bounds is None:
        overrides["bounds"] = input_bounds(cfg)
    if "random_state" in _init_params(cfg.fa):
        overrides["random_state"] = child_seed(cfg.seed, "fa")
    return instantiate(cfg.fa, **overrides)


def _init_params(fa_cfg):
    import importlib
    import inspect

    module, _, name = str(fa_cfg._target_).rpartition(".")
    return inspect.signature(getattr(importlib.import_module(module), name)).parameters


def build_heuristics(a: DictConfig):
    """(filter, blend, transfer) of an agent config (``filter``, ``filter_threshold``, ``blend``,
    ``blend_c``, ``blend_discarded``, ``transfer``): the heuristics of :mod:`sbrl.heuristics`."""
    filter_cls = heuristics.FILTERS[a.filter]
    filter_ = filter_cls(a.filter_threshold) if issubclass(filter_cls, heuristics.RMSEFilter) else filter_cls()
    blend = (heuristics.BLENDS[a.blend](a.blend_c, discarded=a.blend_discarded) if a.blend == "union"
             else heuristics.BLENDS[a.blend]())
    return filter_, blend, heuristics.TRANSFERS[a.transfer]()


def build_fitted_q(cfg: DictConfig):
    from sbrl.agents.fitted_q import FittedQAgent

    a = cfg.agent
    fa = build_fa(cfg)
    filter_, blend, transfer = build_heuristics(a)
    return FittedQAgent(
        env_cfg=cfg.env, fa=fa, filter=filter_, blend=blend, transfer=transfer,
        exploration=instantiate(cfg.exploration), rng=rng(cfg.seed, "exploration"),
        env_seed=child_seed(cfg.seed, "env"), gamma=a.discount, samples_per_minibatch=a.samples_per_minibatch,
        warm_start=a.warm_start, kernel_gamma=cfg.fa.get("gamma"), bellman_target=a.bellman_target,
    )


def run_minibatch_job(cfg: DictConfig, run) -> None:
    """Train the arm for ``agent.n_minibatches``, evaluating greedily after each; log the
    learning curve, the final target FA (``target.npz``) and the evaluation set-up."""
    from sbrl.agents.fitted_q import run_fitted_q

    ev = cfg.evaluation
    starts = fixed_start_states(cfg.env, ev.n_start_states, seed=ev.start_seed)
    n = int(cfg.agent.n_minibatches)
    with tqdm(total=n, desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None) as bar:
        if cfg.agent.kind == "fitted_q":
            agent = build_fitted_q(cfg)
            run_fitted_q(agent, n, starts, ev.max_steps, run.log_metrics, ev.metric, progress=bar)
        else:
            from sbrl.agents.gptd import GPTDAgent, run_online

            agent = GPTDAgent.from_config(cfg, build_fa(cfg))
            run_online(agent, n, int(cfg.agent.samples_per_minibatch), starts, ev.max_steps,
                       run.log_metrics, ev.metric, progress=bar)
    run.log_model("target", agent.model)
    run.log_npz("evaluation", start_states=starts, bounds=np.asarray(agent.inputs.bounds),
                action_values=agent.inputs.action_values)
