"""fRVM-RL with random practice on LunarLander and CarRacing (section 6.3.3, no figure).

The text: "we applied the fRVM-RL to Box2D problems in OpenAI Gym such as CarRacing-v0 and
LunarLander-v2 ... most samples that are collected during practice are only the crashing on
the surface. Thus, without strategic practice sampling, it gathers samples without any
positive bases around the high rewarding states, and resulting bases make feature values to
near-zero ... This problem gets worse in CarRacing-v0 ... Mostly it gathers samples around
the starting position". No parameter is given; ours are in the arms' yaml
(``conf/arm/box2d_practice/``).

The envs are gymnasium's LunarLander-v3 (4 discrete actions) and CarRacing-v3 (5 discrete
actions, its 96 × 96 frame as 12 × 12 grey-level block averages in [0, 1]) as
:mod:`sbrl.envs.box2d`'s subclasses. Neither can be put into a given state, so

- **practice** (:mod:`sbrl.practice`) is its ``dynamics`` mode with uniformly random
  actions — the text's "random practice" can only be a random policy here (and that is what
  gives "most samples ... are only the crashing"): L consecutive samples of random-action
  episodes from the env's start distribution, state-change targets s′ − s, one RVM per state
  dimension, their RVs' union the fixed basis;
- the **greedy evaluation** after every minibatch starts from fixed reset seeds instead of
  fixed start states (:func:`sbrl.agents.common.greedy_evaluation`); its metric is the mean
  return of the greedy episodes.

The job (:func:`run`) is fig-6.3's (:func:`experiments.fig_6_3.practise_for`,
:func:`~experiments.fig_6_3.build_frvm_rl`, chapter 4's loop
:func:`sbrl.agents.fitted_q.run_fitted_q`) with two pieces of evidence for the text's
explanation logged per run:

- ``near_zero_share`` (steps 0, 1 and the last minibatch; also ``near_zero_share_first``
  and ``near_zero_share_last``): the share of the states visited by that evaluation's greedy
  episodes (every step, start included) whose largest kernel feature over the practised
  basis, max over actions a and bases b_j of k((s, a), b_j), is below :data:`NEAR_ZERO`
  (0.01) — where Q is the intercept alone and cannot tell actions apart;
  ``max_feature_median``: the median of that largest feature;
- ``practice_crash_share``: the share of the practice samples in episodes that end in a
  crash (terminal reward −100: LunarLander's crash or flight off screen, CarRacing's exit
  from the playfield), with ``practice_episodes`` (ended by termination) and
  ``practice_crashes``. The practice collection does not keep rewards: the job replays the
  practice actions on a fresh env with the practice seed (the dynamics are deterministic;
  ``practice_replay_exact`` 1 when the replayed states equal the practised ones).

Claim (threshold in CATALOGUE.md):

- C-6.6-box2d-limits: each run's mean return over its last :data:`END` minibatches; the
  larger over the two envs of (mean over runs − the "learned" level), the levels
  :data:`LEARNED` (LunarLander's "solved" 200, and 900 for CarRacing, gymnasium's "solved"
  score); holds when below 0 (neither env learned).
"""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig

from experiments.fig_4_6 import per_run_level
from experiments.fig_6_3 import minibatch_xlabel, practice_summary, run_frvm_rl_job

CLAIMS = ("C-6.6-box2d-limits",)
ARMS = ("lunar_lander", "car_racing")
LABELS = {"lunar_lander": "LunarLander-v3", "car_racing": "CarRacing-v3"}
COLORS = {"lunar_lander": "tab:blue", "car_racing": "tab:red"}
#: the return read as "learned": LunarLander's "solved" (200) and CarRacing's (gymnasium: 900)
LEARNED = {"lunar_lander": 200.0, "car_racing": 900.0}
END = 5  # minibatches: a run's final return is its mean over the last END
NEAR_ZERO = 0.01  # a state's largest kernel feature below this: "feature values near zero"
CRASH_REWARD = -100.0  # the terminal reward of a crash (sbrl.envs.box2d.CRASH_REWARD)

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 10 paper runs (2 envs × 5 seeds) of 2026-12-17 at commit fb95ee8"
PAPER_NOTES_COMMITS = ("fb95ee8",)
PAPER_NOTES = """\
- **Neither env learns** (C-6.6-box2d-limits holds, −636 [−813, −462]): LunarLander's final
  greedy returns are −201 to −759 (the best evaluation of any run −99), CarRacing's −93 in
  every run.
- **LunarLander: the practice is crashes, as the text says, but the features are not near
  zero.** 95% of the practice samples lie in episodes that end in a crash (55 of the 55
  practice episodes that ended); yet only 0-0.1% of the states the greedy lander visits have a
  largest kernel feature below 0.01 (median largest feature 0.93-0.99): with γ_k = 1 on
  inputs standardised by the lander's observation box, the 192-242 bases are broad and cover
  where it flies. It fails otherwise: its fixed-basis fitted Q diverges in 5 of 5 runs
  (learning stopped at minibatches 7-31). A narrower
  kernel brings the text's mechanism: in a 15-minibatch pilot with γ_k = 20, 12-14% of the
  visited states had features near zero (not a committed run).
- **CarRacing: the car stays where it practised.** The greedy car never gets away from the
  start: the largest feature's median over its visited states is 0.996, and its return falls
  to −93 (about −0.1 per frame for 1000 frames, a few tiles) in every run by the last
  minibatch. So the text's "travels far from the starting region with zero feature values"
  never arises here; these runs are also short (15 minibatches, the frames' cost), so they
  say that it does not learn quickly, not that it cannot.
"""


# --------------------------------------------------------------------------------------
# The evidence of the job
# --------------------------------------------------------------------------------------
def largest_features(states: np.ndarray, basis: np.ndarray, inputs, gamma: float) -> np.ndarray:
    """For each state s (rows of ``states``): max over actions a and bases b_j of
    k((s, a), b_j), the RBF kernel of width ``gamma`` on the inputs standardised by
    ``inputs.bounds`` (the fRVM's kernel). 0 for an empty basis."""
    from sbrl.kernels import RBFKernel

    states = np.atleast_2d(np.asarray(states, dtype=float))
    if len(basis) == 0 or len(states) == 0:
        return np.zeros(len(states))
    K = RBFKernel(gamma=float(gamma), bounds=inputs.bounds_list())(inputs.all_actions(states), np.asarray(basis))
    return K.max(axis=1).reshape(len(states), inputs.n_actions).max(axis=1)


def near_zero_share(states: np.ndarray, basis: np.ndarray, inputs, gamma: float,
                    threshold: float = NEAR_ZERO) -> dict:
    """``near_zero_share`` (the share of ``states`` whose largest feature is below
    ``threshold``) and ``max_feature_median`` (:func:`largest_features`)."""
    best = largest_features(states, basis, inputs, gamma)
    if not len(best):
        return {"near_zero_share": float("nan"), "max_feature_median": float("nan")}
    return {"near_zero_share": float(np.mean(best < threshold)), "max_feature_median": float(np.median(best))}


def practice_crashes(env_cfg, samples, env_seed: int, episode_steps=None) -> dict:
    """Replay the practice actions as :func:`sbrl.practice.collect_dynamics` took them (first
    reset seeded by ``env_seed``, a reset on termination or after ``episode_steps``; None: the
    env's registered limit) and count the episodes that end in a crash (terminal reward
    :data:`CRASH_REWARD`). Returns ``practice_crash_share`` (the share of samples in such
    episodes), ``practice_episodes`` (ended by termination), ``practice_crashes`` and
    ``practice_replay_exact`` (1: the replayed next states are the practised ones)."""
    from sbrl.agents.common import as_state, make_env

    env = make_env(env_cfg)
    if episode_steps is None and env.spec is not None:
        episode_steps = env.spec.max_episode_steps
    base = env.unwrapped
    try:
        base.reset(seed=env_seed)
        n = len(samples)
        episode = np.zeros(n, dtype=int)
        crashed, ended, exact = [], 0, True
        k, t_episode = 0, 0
        for i in range(n):
            obs, reward, terminated, _, _ = base.step(int(samples.actions[i]))
            exact = exact and np.allclose(as_state(obs), samples.next_states[i], rtol=0, atol=1e-9)
            episode[i] = k
            t_episode += 1
            if terminated:
                ended += 1
                if reward == CRASH_REWARD:
                    crashed.append(k)
            if terminated or (episode_steps is not None and t_episode >= episode_steps):
                base.reset()
                k, t_episode = k + 1, 0
    finally:
        env.close()
    share = float(np.mean(np.isin(episode, crashed))) if n else 0.0
    return {"practice_crash_share": share, "practice_episodes": float(ended), "practice_crashes": float(len(crashed)),
            "practice_replay_exact": float(exact)}


# --------------------------------------------------------------------------------------
# The job
# --------------------------------------------------------------------------------------
def run(cfg: DictConfig, run) -> None:
    """fig-6.3's fRVM-RL job (:func:`experiments.fig_6_3.run_frvm_rl_job`: practice, then
    fRVM-RL with a greedy evaluation after each minibatch, here from fixed reset seeds) with
    this section's evidence: the practice's crashes (step 0) and the near-zero feature share
    of the evaluations at steps 0, 1 and the last minibatch."""
    from sbrl.seeding import child_seed

    if cfg.agent.kind != "frvm_rl":
        raise ValueError(f"box2d_practice runs fRVM-RL arms only (got agent.kind {cfg.agent.kind!r})")

    def crashes(cfg, practised):
        return practice_crashes(cfg.env, practised.samples, child_seed(cfg.seed, "practice_env"),
                                cfg.agent.practice.episode_steps)

    def observe(agent, practised, log_fn, n):
        # the evaluations record their greedy trajectories (the same episodes: only kept, not re-run)
        evaluate, visited = agent.evaluate, {}

        def recording(start_states, max_steps, record=False):
            result = evaluate(start_states, max_steps, record=True)
            visited["states"] = np.vstack(result["trajectories"])
            return result

        agent.evaluate = recording

        def log_metrics(step, metrics):
            if cfg.evaluation.metric in metrics and step in (0, 1, n):  # an evaluation's record, not the summary
                share = near_zero_share(visited["states"], practised.basis, agent.inputs, float(cfg.fa.gamma))
                metrics = {**metrics, **share}
                if step == 1:
                    metrics["near_zero_share_first"] = share["near_zero_share"]
                if step == n:
                    metrics["near_zero_share_last"] = share["near_zero_share"]
            log_fn(step, metrics)

        return log_metrics

    run_frvm_rl_job(cfg, run, practice_metrics=crashes, observe=observe)


# --------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------
def _scalar(runs, arm: str, name: str):
    frame = runs.of_arm(arm)
    key = f"metrics.{name}"
    return frame[key].to_numpy(float) if key in frame else None


def evidence_notes(runs) -> str:
    """Markdown lines: per env, the near-zero feature shares at the first and last minibatch
    and, for the practice, the share of samples in crashing episodes."""
    rows = []
    for arm in ARMS:
        first, last = _scalar(runs, arm, "near_zero_share_first"), _scalar(runs, arm, "near_zero_share_last")
        if first is None or last is None:
            continue
        crash = _scalar(runs, arm, "practice_crash_share")
        episodes, crashes = _scalar(runs, arm, "practice_episodes"), _scalar(runs, arm, "practice_crashes")
        exact = _scalar(runs, arm, "practice_replay_exact")
        line = (f"- {LABELS[arm]} ({len(first)} runs): greedy-evaluation states whose largest kernel feature over the "
                f"practised basis (max over actions and bases of k((s, a), b_j)) is below {NEAR_ZERO:g}: "
                f"{100 * np.nanmean(first):.1f}% at the first minibatch (runs "
                f"{', '.join(f'{100 * v:.0f}%' for v in first)}), {100 * np.nanmean(last):.1f}% at the last (runs "
                f"{', '.join(f'{100 * v:.0f}%' for v in last)}).")
        if crash is not None:
            line += (f" Practice: {100 * crash.mean():.1f}% of the samples in episodes that end in a crash (terminal "
                     f"reward {CRASH_REWARD:g}); {crashes.sum():.0f} of the {episodes.sum():.0f} practice episodes that ended "
                     f"crashed (all runs)"
                     + ("" if exact is None or exact.all() else "; the replay of the practice did not match in "
                        f"{int((exact == 0).sum())} runs") + ".")
        rows.append(line)
    return "\n".join(rows)


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["return", "near_zero_share", "max_feature_median", "n_active_rv", "train_rmse"])
    curves = curves_by_arm(history, "return")
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.4))
    for ax, arm in zip(axes, ARMS):
        if arm in curves:
            plot_band(ax, *curves[arm], label=f"fRVM-RL (random practice), {len(curves[arm][1])} runs",
                      color=COLORS[arm])
        ax.axhline(LEARNED[arm], color="grey", linestyle=":", linewidth=1, label=f"learned: {LEARNED[arm]:g}")
        ax.set_xlabel(minibatch_xlabel(runs))
        ax.set_ylabel("return of the greedy episodes")
        ax.set_title(f"{LABELS[arm]} ({runs.profile})", fontsize=10)
        ax.legend(fontsize=8)
    fig.suptitle("§6.3.3: fRVM-RL after random practice: mean greedy return with 95% bootstrap band", fontsize=10)
    fig.tight_layout()
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    notes = ["## These runs", "", evidence_notes(runs)]
    notes += [practice_summary(runs, arm, label=LABELS[arm]) for arm in ARMS]
    notes.append(protocol_line(runs, curves))
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    return Rendered(figure=fig, data=data, claims=claims(curves), notes="\n".join(n for n in notes if n is not None),
                    paper_notes=paper_notes)


def protocol_line(runs, curves) -> str:
    from sbrl.report import counted

    parts = [f"{LABELS[a]}: {runs.param('agent.n_minibatches', a)} minibatches of "
             f"{runs.param('agent.samples_per_minibatch', a)} samples, practice L = "
             f"{runs.param('agent.practice.n_samples', a)}, γ_k = {runs.param('fa.gamma', a)}, greedy episodes from "
             f"{counted(runs.param('evaluation.n_start_states', a), 'reset seed')} of at most "
             f"{runs.param('evaluation.max_steps', a)} steps" for a in ARMS if a in curves]
    return (f"- {'; '.join(parts)}. Discount {runs.param('agent.discount')}, c = {runs.param('agent.blend_c')}, "
            f"ε from {runs.param('exploration.start')} to {runs.param('exploration.end')} exponentially over the run.")


def claims(curves):
    from sbrl.report import Claim, Evidence

    statement = "fRVM-RL with random practice fails to learn LunarLander and CarRacing: its bases miss the rewarding states"
    if not all(a in curves for a in ARMS):
        return [Claim("C-6.6-box2d-limits", statement, "needs the lunar_lander and car_racing arms")]
    finals = {a: per_run_level(curves[a][1], curves[a][1].shape[1] - 1, END) for a in ARMS}
    ends = {a: min(END, curves[a][1].shape[1] - 1) for a in ARMS}
    ll, cr = LEARNED["lunar_lander"], LEARNED["car_racing"]
    # "without strategic practice sampling, it gathers samples without any positive bases around the
    # high rewarding states ... This problem gets worse in CarRacing-v0" (§6.3.3): neither env learned,
    # the better of the two still below its "learned" return
    evidence = Evidence(
        statistic=f"each run's mean greedy return over its last {ends['lunar_lander']} (LunarLander) and "
                  f"{ends['car_racing']} (CarRacing) minibatches; the larger of the means over runs minus the "
                  f"learned level, LunarLander − {ll:g} and CarRacing − {cr:g}",
        samples=(finals["lunar_lander"], finals["car_racing"]),
        fn=lambda a, b: float(max(a.mean() - ll, b.mean() - cr)))
    return [Claim(
        "C-6.6-box2d-limits", statement,
        f"final return LunarLander {finals['lunar_lander'].mean():.1f} (learned: {ll:g}), CarRacing "
        f"{finals['car_racing'].mean():.1f} (learned: {cr:g})",
        evidence=evidence,
        note=f"per run: LunarLander {', '.join(f'{v:.0f}' for v in finals['lunar_lander'])}; CarRacing "
             f"{', '.join(f'{v:.0f}' for v in finals['car_racing'])}")]
