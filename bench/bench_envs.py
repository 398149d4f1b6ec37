"""Environment steps per second for every sbrl env, next to gymnasium's classics.

Run as ``python bench/bench_envs.py [--seconds S]``.  Each env is stepped with pre-sampled
random actions (resetting whenever an episode ends, resets included in the time), once through
``gymnasium.make`` (with its default wrappers) and once on ``env.unwrapped``.  Everything runs
in this one process on one core (no env is multi-threaded).  The octopus arm is the inner loop of
every chapter-5 run; its target is at least 3000 steps/s.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym

import sbrl.envs

OCTOPUS_TARGET = 3000.0
REFERENCE_IDS = ("MountainCar-v0", "CartPole-v1")


def steps_per_second(env: gym.Env, seconds: float, seed: int = 0) -> float:
    """Random-action steps per second of ``env`` over about ``seconds`` of wall time."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(4096)]
    env.reset(seed=seed)
    for a in actions[:50]:  # warm-up (numba compile / cache load, first-call overheads)
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    n, elapsed = 0, 0.0
    batch = 256
    start = time.perf_counter()
    while elapsed < seconds:
        for k in range(batch):
            _, _, term, trunc, _ = env.step(actions[(n + k) % len(actions)])
            if term or trunc:
                env.reset()
        n += batch
        elapsed = time.perf_counter() - start
    return n / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement (default 1)")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        try:  # measure on one core
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        except OSError:
            pass

    print(f"# env steps per second, random actions, {args.seconds:g} s per measurement")
    machine = platform.processor() or platform.machine()
    print(f"# python {platform.python_version()}, gymnasium {gym.__version__}, {machine}")
    print(f"{'env id':<26}{'gym.make':>14}{'unwrapped':>14}")
    results = {}
    for env_id in sbrl.envs.ENV_IDS + REFERENCE_IDS:
        wrapped = steps_per_second(gym.make(env_id), args.seconds)
        raw = steps_per_second(gym.make(env_id).unwrapped, args.seconds)
        results[env_id] = (wrapped, raw)
        print(f"{env_id:<26}{wrapped:>14,.0f}{raw:>14,.0f}")
    octo = results["sbrl/OctopusArm-v0"][0]
    verdict = "meets" if octo >= OCTOPUS_TARGET else "BELOW"
    print(f"# sbrl/OctopusArm-v0: {octo:,.0f} steps/s through gym.make, "
          f"{verdict} the {OCTOPUS_TARGET:,.0f} steps/s target")


if __name__ == "__main__":
    main()
