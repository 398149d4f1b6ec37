"""Where the time of a minibatch RL run goes (``make bench``; not a test).

Runs each fig-4.3 arm (RVM-RL, neural fitted Q, GPTD) on mountain car for a few
minibatches of 1000 samples with the paper profile's settings, then prints per arm:
seconds per minibatch split into env stepping, action selection, FA fitting (and Bellman
targets) and the greedy evaluation episodes; µs per env step and per action selection,
and their ratio; and the extrapolated wall time of `make reproduce-fig-4.3` (10 runs × 3
arms × 200 minibatches on all cores). The target: action selection within 3× the bare
env step, and fig-4.3 at paper scale within 15 minutes on 2 cores. Then table-4.1's
actor-critic SVR agent (two AOSVR updates per step) for ``--svr-minibatches`` chunks of
1000 steps: seconds per chunk split into env, action selection, critic, actor and
evaluation, and the extrapolated sweep (10 runs of the paper profile's 30 chunks).

    python bench/bench_rl.py [--minibatches 20] [--cores 2] [--svr-minibatches 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import sbrl  # noqa: F401  (first: from a checkout it puts the checkout's root, with experiments/, on sys.path)
from experiments._rl import build_fa, build_fitted_q
from sbrl.agents.common import fixed_start_states
from sbrl.agents.fitted_q import run_fitted_q
from sbrl.agents.gptd import GPTDAgent, run_online
from sbrl.app import compose_job


def bench_arm(arm: str, minibatches: int) -> dict:
    cfg = compose_job(["experiment=fig_4_3", f"arm=fig_4_3/{arm}", f"agent.n_minibatches={minibatches}"])
    ev = cfg.evaluation
    starts = fixed_start_states(cfg.env, ev.n_start_states, seed=ev.start_seed)
    sink = lambda step, metrics: None
    t0 = time.perf_counter()
    if cfg.agent.kind == "fitted_q":
        agent = build_fitted_q(cfg)
        run_fitted_q(agent, minibatches, starts, ev.max_steps, sink, ev.metric)
    else:
        agent = GPTDAgent.from_config(cfg, build_fa(cfg))
        run_online(agent, minibatches, int(cfg.agent.samples_per_minibatch), starts, ev.max_steps, sink, ev.metric)
    wall = time.perf_counter() - t0
    t = agent.timers
    return {"arm": arm, "wall": wall, "per_minibatch": wall / minibatches, "env": t.env_step / minibatches,
            "select": t.action_selection / minibatches, "fit": (t.fit + t.targets) / minibatches,
            "eval": t.evaluation / minibatches,
            "us_env": 1e6 * t.env_step / max(t.n_env_steps, 1),
            "us_select": 1e6 * t.action_selection / max(t.n_env_steps, 1)}


def bench_svr(minibatches: int) -> dict:
    """table-4.1's svr_ac arm (paper profile) for ``minibatches`` chunks, evaluated after each."""
    from sbrl.agents.svr_actor_critic import SVRActorCriticAgent, run_svr_actor_critic

    cfg = compose_job(["experiment=table_4_1", "arm=table_4_1/svr_ac", f"agent.n_minibatches={minibatches}"])
    ev = cfg.evaluation
    starts = fixed_start_states(cfg.env, ev.n_start_states, seed=ev.start_seed)
    agent = SVRActorCriticAgent.from_config(cfg)
    t0 = time.perf_counter()
    run_svr_actor_critic(agent, minibatches, int(cfg.agent.samples_per_minibatch), starts, ev.max_steps,
                         lambda step, metrics: None, ev.metric)
    wall = time.perf_counter() - t0
    t = agent.timers
    return {"per_minibatch": wall / minibatches, "env": t.env_step / minibatches,
            "select": t.action_selection / minibatches, "critic": t.critic / minibatches,
            "actor": t.actor / minibatches, "eval": t.evaluation / minibatches,
            "paper_minibatches": int(compose_job(["experiment=table_4_1"]).agent.n_minibatches)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minibatches", type=int, default=20)
    parser.add_argument("--cores", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--svr-minibatches", type=int, default=3)
    args = parser.parse_args()
    rows = [bench_arm(arm, args.minibatches) for arm in ("rvm", "nn", "gptd")]
    print(f"fig-4.3 arms on mountain car, {args.minibatches} minibatches of 1000 samples each "
          "(the first minibatches: early, mostly unsuccessful episodes make evaluation dearer than later)")
    print(f"{'arm':6} {'s/minibatch':>11} {'env':>7} {'select':>7} {'fit':>7} {'eval':>7} "
          f"{'µs/env step':>11} {'µs/select':>9} {'select/env':>10}")
    for r in rows:
        print(f"{r['arm']:6} {r['per_minibatch']:11.3f} {r['env']:7.3f} {r['select']:7.3f} {r['fit']:7.3f} "
              f"{r['eval']:7.3f} {r['us_env']:11.2f} {r['us_select']:9.2f} {r['us_select'] / r['us_env']:10.2f}")
    serial = sum(10 * 200 * r["per_minibatch"] for r in rows)
    print(f"extrapolated make reproduce-fig-4.3 (10 runs x 3 arms x 200 minibatches, {args.cores} cores): "
          f"{serial / args.cores / 60:.1f} min (target: 15 min on 2 cores)")
    if args.svr_minibatches:
        r = bench_svr(args.svr_minibatches)
        print(f"\ntable-4.1 actor-critic SVR on mountain car, {args.svr_minibatches} chunks of 1000 steps")
        print(f"{'s/chunk':>8} {'env':>7} {'select':>7} {'critic':>7} {'actor':>7} {'eval':>7}")
        print(f"{r['per_minibatch']:8.3f} {r['env']:7.3f} {r['select']:7.3f} {r['critic']:7.3f} {r['actor']:7.3f} "
              f"{r['eval']:7.3f}")
        sweep = 10 * r["paper_minibatches"] * r["per_minibatch"]
        print(f"extrapolated make reproduce-table-4.1 (10 runs x {r['paper_minibatches']} chunks, {args.cores} cores): "
              f"{sweep / args.cores / 60:.1f} min (the first chunks: the window of 300 samples is filling)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
