"""The online RVM update's cost vs samples seen (section 3.1: memory O((#RV + l)²)).

Streams N samples (default 10,000) one ``partial_fit`` at a time into an oRVM (l = 0) and a
boRVM (l = 10), as online RVM-RL does (with the RV-target refresh of Algorithm 1), and
prints the mean time per update over windows of samples next to the number of stored
samples (RVs + buffer). Then the same for boRVM-RL itself: fig-3.3's agent (Algorithm 1,
β from the stored samples) on the 21-state chain, timed per block of episodes. The update cost should follow the stored count, not the number of
samples seen. The stream is a noisy smooth function of a 2-D input in random order, like the
state-action inputs of an RL agent. Last, the whole step (env, action selection, update) of
the chapter-3 agents of the paper sweeps: fig-3.3's boRVM-RL on 101 states and fig-3.4's
moRVM-RL (ε-greedy) and online GPTD on the marble, in ms per step and the extrapolated CPU
time of 500 episodes of 500 steps (one run).

    python bench/bench_online.py [--samples 10000] [--window 1000] [--episodes 40] [--profile]
                                 [--step-episodes 6]

``--profile`` prints the cProfile top functions of the boRVM stream (where the time goes).
Speed is measured here, never asserted in tests.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

import numpy as np

from sbrl.fa import OnlineRVM


def stream(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, size=(n, 2))
    y = np.sin(6 * X[:, 0]) * np.cos(4 * X[:, 1]) + 0.1 * rng.standard_normal(n)
    return X, y


def run(buffer_size: int, X, y, window: int, refresh: bool = True):
    fa = OnlineRVM(buffer_size=buffer_size, gamma=10.0, bounds=[[0, 0], [1, 1]])
    rows = []
    t_window, n_stored = 0.0, []
    for i in range(len(X)):
        t0 = time.perf_counter()
        fa.partial_fit(X[i:i + 1], y[i:i + 1], refresh_targets=refresh)
        t_window += time.perf_counter() - t0
        n_stored.append(len(fa.stored_t_))
        if (i + 1) % window == 0:
            rows.append((i + 1, 1e3 * t_window / window, int(np.mean(n_stored)), len(fa.relevance_vectors_),
                         fa.n_iter_))
            t_window, n_stored = 0.0, []
    return rows


def run_agent(n_episodes: int, block: int = 5):
    """fig-3.3's boRVM-RL agent on 21 states: (samples seen, ms per update, mean stored, RVs)
    per block of episodes (ε decays over the 500 episodes of the paper run)."""
    from experiments._online import build_agent
    from sbrl.app import compose_job

    agent = build_agent(compose_job(["experiment=fig_3_3", "arm=fig_3_3/n21"]))
    rows = []
    t0, s0, stored = agent.time_fit, agent.samples, []
    for e in range(1, n_episodes + 1):
        agent.run_episode(500)
        stored.append(len(agent.model.stored_t_))
        if e % block == 0:
            rows.append((agent.samples, 1e3 * (agent.time_fit - t0) / (agent.samples - s0), int(np.mean(stored)),
                         len(agent.model.relevance_vectors_)))
            t0, s0, stored = agent.time_fit, agent.samples, []
    return rows


#: The chapter-3 agents whose whole step is timed: (label, experiment, arm).
SWEEP_AGENTS = (("fig-3.3 boRVM-RL, 101 states", "fig_3_3", "fig_3_3/n101"),
                ("fig-3.4 moRVM-RL, eps-greedy", "fig_3_4", "fig_3_4/morvm_egreedy"),
                ("fig-3.4 online GPTD", "fig_3_4", "fig_3_4/gptd"))


def time_agent_steps(experiment: str, arm: str, n_episodes: int, steps: int = 500):
    """(ms per step wall, ms per step CPU, bases at the end) of the arm's agent (paper config,
    seed 0) over ``n_episodes`` learning episodes, after one short warm-up episode (compiles,
    first imports); greedy evaluation excluded."""
    from experiments._online import build_agent
    from sbrl.app import compose_job

    agent = build_agent(compose_job(["profile=paper", f"experiment={experiment}", f"arm={arm}", "seed=0"]))
    agent.run_episode(20)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n_episodes):
        m = agent.run_episode(steps)
    n = n_episodes * steps
    return 1e3 * (time.perf_counter() - t0) / n, 1e3 * (time.process_time() - c0) / n, int(m["n_rv"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=10_000)
    p.add_argument("--window", type=int, default=1000)
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--profile", action="store_true")
    p.add_argument("--step-episodes", type=int, default=6, help="episodes per agent of the whole-step timing")
    args = p.parse_args()
    X, y = stream(args.samples)
    for name, l in (("oRVM (l = 0)", 0), ("boRVM (l = 10)", 10)):
        rows = run(l, X, y, args.window)
        print(f"\n{name}: {args.samples} samples, partial_fit(refresh_targets=True) one at a time")
        print(f"{'samples seen':>12} {'ms/update':>10} {'stored (RV+buffer)':>19} {'RVs':>5} {'iter':>5}")
        for seen, ms, stored, n_rv, n_iter in rows:
            print(f"{seen:>12} {ms:>10.2f} {stored:>19} {n_rv:>5} {n_iter:>5}")
        first, last = rows[0], rows[-1]
        ratio = last[1] / first[1]
        print(f"  cost ratio last/first window: {ratio:.2f} while samples seen grew {last[0] / first[0]:.0f}x "
              f"and stored samples {first[2]} -> {last[2]}: the cost follows the stored count, "
              f"not the samples seen" if ratio < 0.5 * last[0] / first[0] else
              f"  cost ratio last/first window: {ratio:.2f} (samples seen grew {last[0] / first[0]:.0f}x)")
    rows = run_agent(args.episodes)
    print(f"\nboRVM-RL (fig-3.3's n21 arm, paper config): {args.episodes} episodes of 500 steps, "
          "one partial_fit per step")
    print(f"{'samples seen':>12} {'ms/update':>10} {'stored (RV+buffer)':>19} {'RVs':>5}")
    for seen, ms, stored, n_rv in rows:
        print(f"{seen:>12} {ms:>10.3f} {stored:>19} {n_rv:>5}")
    print(f"\nthe whole step of the chapter-3 sweep agents (paper config, seed 0, the first "
          f"{args.step_episodes} episodes of 500 steps; evaluation excluded)")
    print(f"{'agent':32} {'ms/step':>8} {'CPU ms/step':>11} {'bases':>6} {'CPU min/run':>11}")
    for label, experiment, arm in SWEEP_AGENTS:
        wall, cpu, bases = time_agent_steps(experiment, arm, args.step_episodes)
        print(f"{label:32} {wall:8.3f} {cpu:11.3f} {bases:6d} {cpu * 500 * 500 / 6e4:11.1f}")
    if args.profile:
        n = min(args.samples, 2000)
        prof = cProfile.Profile()
        prof.enable()
        run(10, X[:n], y[:n], n)
        prof.disable()
        out = io.StringIO()
        pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(18)
        print(f"\ncProfile, boRVM (l = 10), {n} samples, by own time:\n" + out.getvalue())


if __name__ == "__main__":
    main()
