"""Time of chapter 5's gradient action searches on octopus-arm shapes (not a test).

The Bellman max y = r + γ max_a Q(s', a) over a batch of next states, ``max_q``, as the
per-state loop of one SCG ascent per state (``ActionSearch.max_q``, the code before the
lockstep search) and as the lockstep SCG (``GradientSearch.max_q`` /
``RVStartedGradientSearch.max_q``: :func:`sbrl.optim.scg.scg_batch`), and one greedy action
selection (``select``, unchanged). 88-D state, 30-D action in [0, 1] (the octopus arm);
Q: the 20-20 network and a BlendedRVM with a state × action product kernel.

    python bench/bench_action_search.py [--states 1000] [--loop-states 200] [--rvs 50] [--iters 20]

The loop is timed on ``--loop-states`` states and scaled to ``--states`` (it is linear in
them); the lockstep result is checked against the loop on those states.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sbrl.action_search import ActionBox, ActionSearch, GradientSearch, RVStartedGradientSearch
from sbrl.fa.blended import BlendedRVM
from sbrl.fa.nn import MLPQNetwork
from sbrl.kernels import ProductKernel, RBFKernel

DS, DA = 88, 30


def models(n_rvs: int, rng: np.random.Generator):
    X = np.hstack([rng.normal(size=(500, DS)), rng.uniform(0, 1, (500, DA))])
    y = np.sin(X[:, :DS] @ rng.normal(size=DS) / 10) + np.cos(3 * X[:, DS:] @ rng.normal(size=DA) / 5)
    net = MLPQNetwork(hidden=(20, 20), scg_iterations=20, random_state=0).fit(X, y)
    kern = ProductKernel([RBFKernel(0.05), RBFKernel(0.5)], dims=[list(range(DS)), list(range(DS, DS + DA))])
    rvm = BlendedRVM(kern, DS + DA)
    rvm.set(X[:n_rvs], rng.normal(size=n_rvs), 0.1)
    return {"NN 20-20": net, f"BlendedRVM {n_rvs} RVs": rvm}


def clock(fn, repeat=1):
    t = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return (time.perf_counter() - t) / repeat, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--loop-states", type=int, default=200)
    ap.add_argument("--rvs", type=int, default=50)
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--selects", type=int, default=20)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    box = ActionBox(np.zeros(DA), np.ones(DA))
    S = rng.normal(size=(args.states, DS))
    starts = rng.uniform(0, 1, (args.states, DA))
    m = args.loop_states
    for name, q in models(args.rvs, rng).items():
        searches = {"GradientSearch(previous)": GradientSearch(box, args.iters, start="previous")}
        if isinstance(q, BlendedRVM):
            searches["GradientSearch(best_rv)"] = GradientSearch(box, args.iters)
            searches["RVStarted(max_starts=5)"] = RVStartedGradientSearch(box, args.iters, max_starts=5)
        for sname, search in searches.items():
            t_loop, y_loop = clock(lambda: ActionSearch.max_q(search, q, S[:m], starts[:m]))
            t_lock, y_lock = clock(lambda: search.max_q(q, S, starts))
            rel = np.abs(y_lock[:m] - y_loop) / np.maximum(np.abs(y_loop), 1e-300)
            t_sel, _ = clock(lambda: search.select(q, S[0], rng, start=starts[0]), args.selects)
            print(f"{name:22s} {sname:25s} max_q over {args.states} states: loop {t_loop * args.states / m:7.2f} s "
                  f"(timed on {m}), lockstep {t_lock:6.2f} s  ×{t_loop * args.states / m / t_lock:5.1f}; "
                  f"|rel diff| median {np.median(rel):.1e} max {rel.max():.1e}; "
                  f"select {1e3 * t_sel:6.1f} ms", flush=True)


if __name__ == "__main__":
    main()
