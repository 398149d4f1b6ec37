"""Support vectors of actor-critic SVR-RL vs relevance vectors of RVM-RL (Table 4.1, section 4.3).

The dissertation repeats mountain car 10 times with each method and tabulates the final
number of support vectors of "the SVR-RL, actor-critic model by Lee, et al. [62]" (mean 286,
median 128.5, min 19, max 852) beside the relevance vectors of RVM-RL (11.5, 10.5, 8, 45).

Our SVR side is :mod:`sbrl.agents.svr_actor_critic` (its docstring gives our reading of
ref. [62], whose text we could not consult), run here over seeds; its count is the support
vectors of both of its SVRs (critic + actor: every kernel centre the agent must keep), the
critic's and the actor's shown too. Our RVM side is the final ``n_rv`` (the RVs of the
target Q) of the ``rvm`` arm of fig-4.3, read from that figure's runs of the same profile —
this module trains no RVM. Both agents see mountain car through the same protocol:
minibatch-sized chunks of 1000 samples, γ = 0.99, greedy evaluation from fixed starts.

C-4.1-sparser is decided by the ratio of the medians over runs, SVs / RVs, against its
threshold in CATALOGUE.md (at least 10: the table's medians, 128.5 and 10.5, differ by 12×).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from typing import List

import numpy as np
from omegaconf import DictConfig
from tqdm import tqdm

from sbrl.config import PRIMARY

log = logging.getLogger(__name__)

CLAIMS = ("C-4.1-sparser",)
#: Table 4.1 of the dissertation: (mean, median, min, max) over 10 runs.
PAPER = {"SVM": (286.0, 128.5, 19.0, 852.0), "RVM": (11.5, 10.5, 8.0, 45.0)}
#: the dissertation's mountain-car protocol (§4.2.1): minibatches per run, samples per minibatch
PAPER_MINIBATCHES, PAPER_SAMPLES = 200, 1000
RVM_FIGURE, RVM_ARM = "fig-4.3", "rvm"
SV_KEYS = ("n_sv", "n_sv_critic", "n_sv_actor")


def run(cfg: DictConfig, run) -> None:
    """Train the actor-critic SVR agent for one seed; log its SV counts per minibatch and
    its two SVRs (``svr.npz``)."""
    from sbrl.agents.common import fixed_start_states
    from sbrl.agents.svr_actor_critic import SVRActorCriticAgent, run_svr_actor_critic

    ev, a = cfg.evaluation, cfg.agent
    starts = fixed_start_states(cfg.env, ev.n_start_states, seed=ev.start_seed)
    agent = SVRActorCriticAgent.from_config(cfg)
    n = int(a.n_minibatches)
    t0, cpu0 = time.perf_counter(), time.process_time()
    with tqdm(total=n, desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None) as bar:
        run_svr_actor_critic(agent, n, int(a.samples_per_minibatch), starts, ev.max_steps, run.log_metrics,
                             ev.metric, progress=bar)
    # wall clock and this process's CPU time (they differ when other jobs share the cores)
    run.log_metrics(n, {"run_seconds": time.perf_counter() - t0, "run_cpu_seconds": time.process_time() - cpu0,
                        "max_samples": float(a.max_samples)})
    run.log_npz("svr", **agent.snapshot(), start_states=starts)


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------
def count_statistics(counts) -> dict:
    """Mean, median, min and max of per-run counts (Table 4.1's columns)."""
    counts = np.asarray(counts, dtype=float)
    return {"mean": float(counts.mean()), "median": float(np.median(counts)), "min": float(counts.min()),
            "max": float(counts.max()), "runs": int(counts.size)}


def final_values(history, keys):
    """Per seed, the value of each metric at its last logged step (the end of the run)."""
    last = (history[history["key"].isin(keys)].sort_values("step")
            .groupby(["seed", "key"]).tail(1)
            .pivot_table(index="seed", columns="key", values="value"))
    steps = history[history["key"].isin(keys)].groupby("seed")["step"].max().rename("minibatches")
    return last.join(steps).reset_index()


def load_rvm(profile: str, reading: str = PRIMARY):
    """(final n_rv per seed, n_rv history, None) of fig-4.3's rvm arm under ``reading`` (the
    text's seeds only), or (None, None, why not)."""
    from sbrl.report import load_runs

    try:
        fig = load_runs(RVM_FIGURE, profile=profile)
    except LookupError as err:
        log.info("no RVM-RL runs to compare with: %s", err)
        return None, None, f"{RVM_FIGURE} has no FINISHED {profile} runs in this store; run `make reproduce-fig-4.3` first"
    n_text = fig_4_3_runs(profile)
    rvm = fig.frame[(fig.frame["arm"] == RVM_ARM) & (fig.frame["reading"] == reading)
                    & (fig.frame["seed"] < n_text)]
    if rvm.empty:
        return None, None, f"{RVM_FIGURE} has no FINISHED {profile} runs of its {RVM_ARM} arm; run `make reproduce-fig-4.3` first"
    history = dataclasses.replace(fig, frame=rvm.reset_index(drop=True)).metric_history(["n_rv"])
    if history.empty:
        return None, None, f"the {RVM_FIGURE} {RVM_ARM} runs logged no n_rv"
    return final_values(history, ["n_rv"]), history, None


def fig_4_3_runs(profile: str) -> int:
    """The text's number of fig-4.3 runs per arm at ``profile`` (its extra seeds left out)."""
    from sbrl.report import _experiment_specs

    return int(_experiment_specs()[RVM_FIGURE][1]["scales"][profile]["runs"])


def readings_read(profile: str) -> List[str]:
    """fig-4.3's readings other than the primary under which its store holds RVM-RL runs for
    every one of the text's seeds: the report renders the table under each of them (its SVR
    runs, which no reading changes, beside RVM-RL's of that reading)."""
    from sbrl.app import readings_of
    from sbrl.report import load_runs

    try:
        frame = load_runs(RVM_FIGURE, profile=profile).frame  # once: the seeds are in the frame
    except LookupError:
        return []
    n_text = fig_4_3_runs(profile)
    seeds = frame[(frame["arm"] == RVM_ARM) & (frame["seed"] < n_text)].groupby("reading")["seed"].nunique()
    return [r for r in readings_of("fig_4_3")[1:] if seeds.get(r, 0) >= n_text]


def other_readings(sv_counts, profile: str) -> str:
    """C-4.1-sparser's ratio with RVM-RL's RVs from each other reading of fig-4.3 that its
    store holds for the rvm arm (the RV count moves with how RVs are transferred)."""
    from sbrl.app import readings_of
    from sbrl.report import Evidence
    from sbrl.report.studies import calibrated_note
    from sbrl.report.verdicts import interval

    lines = []
    for reading in readings_of("fig_4_3")[1:]:
        rvm, _, missing = load_rvm(profile, reading)
        if rvm is None or len(rvm) < fig_4_3_runs(profile):
            continue  # not run, or the reading leaves RVM-RL as it is (its primary runs stand in)
        rv = rvm["n_rv"].to_numpy(float)
        ev = Evidence(statistic="", samples=(sv_counts, rv), fn=median_ratio)
        lo, hi = interval(ev)
        calibrated = calibrated_note(CLAIMS[0], reading, "")
        lines.append(f"- `{reading}`: RVs median {np.median(rv):.1f} (mean {rv.mean():.1f}, {len(rv)} runs), "
                     f"median ratio {ev.value():.1f}x [{lo:.1f}, {hi:.1f}]" + (f"; {calibrated}" if calibrated else ""))
    if not lines:
        return ""
    return ("\n## RVM-RL's RVs under fig-4.3's other readings\n\nThe claim above takes fig-4.3's primary reading. "
            "Its other readings change RVM-RL, and with it the RV count (same SVR runs):\n\n" + "\n".join(lines) + "\n")


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Rendered, curves_by_arm, plot_band

    history = runs.metric_history([*SV_KEYS, "steps", "run_seconds", "run_cpu_seconds", "max_samples"])
    sv = final_values(history, list(SV_KEYS))
    extra = final_values(history, ["steps", "run_seconds", "run_cpu_seconds", "max_samples"]).drop(columns="minibatches")
    sv = sv.merge(extra, on="seed", how="left")
    rvm, rvm_history, rvm_missing = load_rvm(runs.profile, runs.reading)

    stats = {key: count_statistics(sv[key]) for key in SV_KEYS}
    rv_stats = count_statistics(rvm["n_rv"]) if rvm is not None else None

    # ----- data.csv: the per-run counts --------------------------------------------------
    rows = [dict(method="svr_actor_critic", seed=int(r.seed), count=r.n_sv, n_sv_critic=r.n_sv_critic,
                 n_sv_actor=r.n_sv_actor, minibatches=int(r.minibatches), final_steps=r.steps,
                 run_seconds=getattr(r, "run_seconds", np.nan), run_cpu_seconds=getattr(r, "run_cpu_seconds", np.nan))
            for r in sv.itertuples(index=False)]
    if rvm is not None:
        rows += [dict(method="rvm_rl", seed=int(r.seed), count=r.n_rv, minibatches=int(r.minibatches))
                 for r in rvm.itertuples(index=False)]
    data = pd.DataFrame(rows, columns=["method", "seed", "count", "n_sv_critic", "n_sv_actor", "minibatches",
                                       "final_steps", "run_seconds", "run_cpu_seconds"])

    # ----- the figure: Table 4.1 with ours beside the paper's, the growth, the learning ---
    # the table across the top, the growth and the learning curve below: readable at a page's width
    fig = plt.figure(figsize=(10, 7.6))
    grid = fig.add_gridspec(2, 2, height_ratios=[0.8, 1])
    ax_table, ax_growth, ax_steps = fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    _draw_table(ax_table, stats, rv_stats, runs.profile)
    arm = runs.arms[0]
    for key, label in (("n_sv", "SVR-RL: critic + actor SVs"), ("n_sv_critic", "critic SVs"),
                       ("n_sv_actor", "actor SVs")):
        c = curves_by_arm(history, key).get(arm)
        if c is not None:
            plot_band(ax_growth, *c, label=label)
    if rvm_history is not None:
        c = curves_by_arm(rvm_history, "n_rv").get(RVM_ARM)
        if c is not None:
            plot_band(ax_growth, *c, label="RVM-RL: RVs (fig-4.3)", color="black")
    for w in sorted(set(sv["max_samples"].dropna().astype(int))) if "max_samples" in sv else []:
        ax_growth.axhline(2 * w, color="grey", linestyle=":", linewidth=1,
                          label=f"bound: 2 x {w}-sample windows")
    ax_growth.set_xlabel("minibatch (chunk of samples)")
    ax_growth.set_ylabel("number of kernel bases")
    ax_growth.set_title("growth over minibatches (mean, 95% band)", fontsize=9)
    ax_growth.legend(fontsize=8)
    steps = curves_by_arm(history, "steps").get(arm)
    if steps is not None:
        plot_band(ax_steps, *steps, label="SVR-RL (actor-critic)")
        ax_steps.legend(fontsize=8)
    ax_steps.set_xlabel("minibatch")
    ax_steps.set_ylabel("steps to reach the goal (greedy)")
    ax_steps.set_title("the SVR agent's learning curve", fontsize=9)
    under = "" if runs.reading == PRIMARY else f"; RVM-RL under reading {runs.reading}"
    fig.suptitle(f"table-4.1: support vectors vs relevance vectors, mountain car ({runs.profile}, "
                 f"{len(runs)} SVR runs{under})")
    fig.tight_layout()

    window = sorted(set(sv["max_samples"].dropna().astype(int))) if "max_samples" in sv else []
    sv_counts, rv_counts = sv["n_sv"].to_numpy(float), None if rvm is None else rvm["n_rv"].to_numpy(float)
    claim = _claim(stats["n_sv"], rv_stats, rvm_missing, window, sv, sv_counts, rv_counts)
    notes = _notes(sv, window, runs) + (other_readings(sv_counts, runs.profile)
                                        if rvm is not None and runs.reading == PRIMARY else "")
    return Rendered(figure=fig, data=data, claims=[claim], notes=notes)


def _fmt(s) -> str:
    return f"mean {s['mean']:.1f}, median {s['median']:.1f}, min {s['min']:.0f}, max {s['max']:.0f} ({s['runs']} runs)"


def median_ratio(sv_counts, rv_counts) -> float:
    """median SVs / median RVs over runs (a median below one RV counts as one)."""
    return float(np.median(sv_counts) / max(np.median(rv_counts), 1.0))


def _claim(sv, rv, rv_missing, window, frame, sv_counts, rv_counts):
    """C-4.1-sparser from the per-run counts (``sv_counts``: critic + actor SVs of each SVR-RL
    run; ``rv_counts``: final RVs of each RVM-RL run of fig-4.3) and their statistics."""
    from sbrl.report import Claim, Evidence
    from sbrl.report.verdicts import threshold_value

    # "at least ten times fewer" reads table 4.1's medians (§4.3, p. 62), 128.5 SVs vs 10.5
    # RVs, a ratio of 12
    ratio = threshold_value("C-4.1-sparser")
    text = f"RVM-RL's median count at least {ratio:g}x below the SVR agent's (paper: 128.5 SVs vs 10.5 RVs)"
    horizon = f"SV counts after {int(frame['minibatches'].max())} minibatches"
    bound = f"; each SVR keeps at most {window[0]} samples, so the count is at most {2 * window[0]}" if len(window) == 1 else ""
    if rv is None:
        return Claim("C-4.1-sparser", text, f"SVR-RL SVs: {_fmt(sv)}; RVM-RL: no runs",
                     note=f"undecided: {rv_missing}")
    measured = (f"SVR-RL SVs (critic + actor): {_fmt(sv)}; RVM-RL RVs: {_fmt(rv)}; "
                f"median ratio {median_ratio(sv_counts, rv_counts):.1f}x")
    evidence = Evidence(statistic="median over runs of the final SVs (critic + actor) of SVR-RL / median over runs "
                                  f"of the final RVs of RVM-RL ({RVM_FIGURE} {RVM_ARM} arm)",
                        samples=(sv_counts, rv_counts), fn=median_ratio)
    return Claim("C-4.1-sparser", text, measured, evidence=evidence, note=f"{horizon}{bound}")


def _draw_table(ax, stats, rv_stats, profile) -> None:
    ax.axis("off")
    fmt = lambda s: [f"{s['mean']:.1f}", f"{s['median']:.1f}", f"{s['min']:.0f}", f"{s['max']:.0f}", f"{s['runs']}"]
    rows = [("SVM, paper (actor-critic SVR-RL [62])", [*(f"{v:g}" for v in PAPER["SVM"]), "10"]),
            (f"SVM, ours: critic + actor ({profile})", fmt(stats["n_sv"])),
            ("    critic only", fmt(stats["n_sv_critic"])),
            ("    actor only", fmt(stats["n_sv_actor"])),
            ("RVM, paper (RVM-RL)", [*(f"{v:g}" for v in PAPER["RVM"]), "10"]),
            (f"RVM, ours: fig-4.3 rvm arm ({profile})", fmt(rv_stats) if rv_stats else ["n/a"] * 4 + ["0"])]
    table = ax.table(cellText=[r[1] for r in rows], rowLabels=[r[0] for r in rows],
                     colLabels=["Mean", "Median", "Min", "Max", "runs"], loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.scale(0.75, 1.6)
    for (r, c), cell in table.get_celld().items():
        if r in (1, 5):  # the dissertation's rows
            cell.set_facecolor("#eeeeee")
    ax.set_title("Table 4.1: number of SVs and RVs in mountain car (final, per run)", fontsize=10)


def _notes(sv, window, runs) -> str:
    learned = (f"- The SVR agent's greedy policy needs {sv['steps'].mean():.0f} steps to the goal at the end of "
               f"the run, averaged over runs and start states ({runs.param('evaluation.max_steps')} = never "
               "reached): the counts are those of the agent as it is, learning or not.\n" if "steps" in sv else "")
    timing = ""
    for key, what in (("run_seconds", "Wall-clock"), ("run_cpu_seconds", "CPU")):
        seconds = sv[key].dropna() if key in sv else []
        if len(seconds):
            timing += (f" {what} time per run: mean {np.mean(seconds):.0f} s (min {np.min(seconds):.0f}, "
                       f"max {np.max(seconds):.0f}).")
    minibatches = int(sv["minibatches"].max()) if len(sv) else 0
    samples = runs.param("agent.samples_per_minibatch")
    budget = ""
    cpu = sv["run_cpu_seconds"].dropna() if "run_cpu_seconds" in sv else []
    if len(cpu) and minibatches and samples.isdigit():
        updates = 2 * minibatches * int(samples)  # critic and actor, one update each per step
        per_update = float(np.mean(cpu)) / updates
        full = per_update * 2 * PAPER_MINIBATCHES * PAPER_SAMPLES
        budget = (f"- Budget: these runs spent {1000 * per_update:.1f} ms of CPU per SVR update on average (two "
                  f"updates per step, our Python AOSVR's bookkeeping), so the full protocol of {PAPER_MINIBATCHES} minibatches "
                  f"of {PAPER_SAMPLES} steps would take about {full / 60:.0f} min of CPU per run; the paper profile of "
                  "this table therefore learns for fewer minibatches (`scales.paper.n_minibatches`; the full protocol "
                  f"is `agent.n_minibatches={PAPER_MINIBATCHES}`).{timing}\n")
    elif timing:
        budget = f"- Budget:{timing}\n"
    return (
        "## Protocol and choices\n\n"
        f"- These runs: {minibatches} minibatches of {samples} samples per run, {len(sv)} seeds.\n"
        "- SVR side: `sbrl.agents.svr_actor_critic` — our reading of Lee, Kim & Lee (2010), ref. [62], "
        "whose text we could not consult: a Sutton & Barto (1998, section 6.6) actor-critic whose critic "
        "V(s) and actor preferences p(s, a) are accurate online SVRs (Ma et al. 2003), one new sample each "
        "per step; Gibbs softmax over p. Its parameters are not in the dissertation; ours are from pilots "
        "(`conf/arm/table_4_1/svr_ac.yaml`).\n"
        f"- Each SVR keeps a sliding window of its most recent samples ({', '.join(map(str, window)) or '?'}): "
        f"without it the kernel matrix would grow with every sample, to {PAPER_MINIBATCHES * PAPER_SAMPLES:,} x "
        f"{PAPER_MINIBATCHES * PAPER_SAMPLES:,} over the dissertation's {PAPER_MINIBATCHES} minibatches of "
        f"{PAPER_SAMPLES} samples. The window bounds each SVR's count by its size.\n"
        "- The count compared is critic + actor SVs (samples with a nonzero theta: AOSVR's margin and error "
        "sets) at the end of the run; RVM-RL's is the final `n_rv` of fig-4.3's rvm arm.\n"
        + budget
        + learned
    )
