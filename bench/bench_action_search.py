"""Time of chapter 5's action selection per step, on octopus-arm shapes (not a test).

For each component of :mod:`sbrl.action_search` — RV sampling (eq. 5.2; by ``predict``, the
committed runs' arithmetic, and ``factorised``), gradient search on
the network (§5.1.1) and on the RVM (eq. 5.1), gradient search from the RV actions (§5.4) —
one greedy action selection (``select``) and the Bellman max over a batch of next states
(``max_q``), for the compiled search (:mod:`sbrl.action_objectives`, the default) and the
numpy one (``compiled=False``), beside one bare step of the octopus arm (the issue's target:
RV sampling ≤ 5× a step). 88-D state, 30-D action in [0, 1]; Q: the 20-20 network and the one
RVM (BlendedRVM) with the RBF on [s, a] (fig-5.5's kernel, γ_k = 10 on standardised inputs)
and with a state × action product kernel.

    python bench/bench_action_search.py [--states 1000] [--rvs 100] [--iters 20] [--selects 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sbrl.action_search import ActionBox, GradientSearch, RVSampling, RVStartedGradientSearch
from sbrl.envs.octopus_arm import OctopusArmEnv
from sbrl.fa.blended import BlendedRVM
from sbrl.fa.nn import MLPQNetwork
from sbrl.kernels import ProductKernel, RBFKernel

DS, DA = 88, 30


def models(n_rvs: int, rng: np.random.Generator):
    X = np.hstack([rng.normal(size=(500, DS)), rng.uniform(0, 1, (500, DA))])
    y = np.sin(X[:, :DS] @ rng.normal(size=DS) / 10) + np.cos(3 * X[:, DS:] @ rng.normal(size=DA) / 5)
    net = MLPQNetwork(hidden=(20, 20), scg_iterations=20, random_state=0).fit(X, y)
    bounds = ([-3.0] * DS + [0.0] * DA, [3.0] * DS + [1.0] * DA)
    rbf = BlendedRVM(RBFKernel(10.0 / DS, bounds=bounds), DS + DA)  # a kernel that is not ~0 between states
    rbf.set(X[:n_rvs], rng.normal(size=n_rvs), 0.1)
    kern = ProductKernel([RBFKernel(0.05), RBFKernel(0.5)], dims=[list(range(DS)), list(range(DS, DS + DA))])
    prod = BlendedRVM(kern, DS + DA)
    prod.set(X[:n_rvs], rng.normal(size=n_rvs), 0.1)
    return {"NN 20-20": net, f"RVM RBF [s,a], {n_rvs} RVs": rbf, f"RVM product kernel, {n_rvs} RVs": prod}


def clock(fn, repeat=1):
    fn()  # compile / warm caches
    t = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return (time.perf_counter() - t) / repeat, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--rvs", type=int, default=100)
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--selects", type=int, default=200)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    box = ActionBox(np.zeros(DA), np.ones(DA))
    S = rng.normal(size=(args.states, DS))
    starts = rng.uniform(0, 1, (args.states, DA))

    env = OctopusArmEnv()
    env.reset(seed=0)
    a = rng.uniform(0, 1, DA)
    t_step, _ = clock(lambda: env.step(a), args.selects)
    print(f"octopus arm: one bare step {1e3 * t_step:.3f} ms")

    print(f"{'Q':32s} {'search':28s} {'select (ms)':>12s} {'× step':>7s} {'max_q over %d states (s)' % args.states:>26s}")
    for name, q in models(args.rvs, rng).items():
        searches = {}
        if isinstance(q, BlendedRVM):
            searches["RVSampling (predict)"] = RVSampling(box)
            searches["RVSampling, factorised"] = RVSampling(box, factorised=True)
        for compiled in (True, False):
            tag = "compiled" if compiled else "numpy"
            searches[f"Gradient(previous), {tag}"] = GradientSearch(box, args.iters, start="previous", compiled=compiled)
            if isinstance(q, BlendedRVM):
                searches[f"RVStarted(5), {tag}"] = RVStartedGradientSearch(box, args.iters, max_starts=5,
                                                                          compiled=compiled)
        for sname, search in searches.items():
            n_sel = args.selects if "numpy" not in sname else max(args.selects // 10, 5)
            t_sel, _ = clock(lambda: [search.select(q, s, rng, start=starts[i]) for i, s in enumerate(S[:n_sel])])
            t_sel /= n_sel
            t_max, _ = clock(lambda: search.max_q(q, S, starts))
            print(f"{name:32s} {sname:28s} {1e3 * t_sel:12.3f} {t_sel / t_step:7.1f} {t_max:26.3f}", flush=True)


if __name__ == "__main__":
    main()
