"""Predicting the success of practice from its diagnostics (Table 6.1 and Figure 6.6, section 6.4.2).

100 runs of practice + fRVM-RL on pole balancing, each fig-6.4's ``frvm`` job (the job is
fig-6.3's, :func:`experiments.fig_6_3.run`, which logs the practice diagnostics at step 0).
Per run:

- **the 12 features**: for each of the 4 state dimensions d, the practice RVM's training
  RMSE (``practice_rmse_d``), its variance — read as the mean predictive variance over the
  practice inputs, 1/β + φᵀΣφ (``practice_pred_var_d``; the noise variance 1/β alone is
  logged too) — and its log likelihood, the log evidence at the end of the fit
  (``practice_log_evidence_d``) (:func:`sbrl.practice.diagnostics`);
- **the average reward**: the run's greedy average reward per step over its last
  :data:`END` minibatches (fig-6.4's level); **the label**: average reward > 0.9 ("The label
  is set to true if the mean reward is greater than 0.9").

Four classifiers from scikit-learn, each on the features standardised (a pipeline with
``StandardScaler``), as the text lists them:

- LDA (``LinearDiscriminantAnalysis``), QDA (``QuadraticDiscriminantAnalysis``);
- linear logistic regression (``LogisticRegression``, L2 with C = 1);
- nonlinear logistic regression: the name Anderson's group at Colorado State gives to a
  neural-network classifier with a logistic (softmax) output; here one hidden layer of
  :data:`HIDDEN` tanh units trained by L-BFGS (``MLPClassifier``), a choice the text does not
  state.

The text's table reads as **training accuracy** (nonlinear logistic regression 100 of 100);
the report gives it and, beside it, the stratified 5-fold cross-validated accuracy and the
majority-class rate (what a constant prediction scores); and, since a label no run reaches
tells nothing about the features, the same classifiers against the runs' median average
reward (a supplementary table; no claim rests on it).

Claim (threshold in CATALOGUE.md):

- C-6.1-nonlinear-best: nonlinear logistic regression's training accuracy minus the best
  of the other three's (> 0: it separates best); its interval from
  :data:`N_RESAMPLES` bootstrap resamples of the runs, each refitting all four. With every
  run on one side of 0.9 there is nothing to classify: every classifier is the constant
  prediction (100%), the margin 0, and the claim fails.
"""

from __future__ import annotations

import warnings
from typing import Dict, List

import numpy as np

from experiments.fig_6_3 import run  # noqa: F401  (the job: practice + fRVM-RL)

CLAIMS = ("C-6.1-nonlinear-best",)
N_DIMS = 4          # the pole's state: x, ẋ, θ, θ̇
FEATURES = ("rmse", "pred_var", "log_evidence")
FEATURE_LABELS = {"rmse": "practice RMSE", "pred_var": "predictive variance", "log_evidence": "log likelihood"}
DIM_LABELS = ("x", "ẋ", "θ", "θ̇")
SUCCESS = 0.9       # "the label is set to true if the mean reward is greater than 0.9"
END = 10            # minibatches: a run's average reward is its greedy level over the last END
HIDDEN = 10         # hidden tanh units of the nonlinear logistic regression
CV_FOLDS = 5
N_RESAMPLES = 200   # bootstrap resamples of the claim (each refits the four classifiers)
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 100 paper runs of 2026-12-17 at commit 633710d"
PAPER_NOTES_COMMITS = ("633710d",)
PAPER_NOTES = """\
- **No run succeeds, so the text's label has one class.** These are fig-6.4's fRVM-RL runs,
  whose fixed-basis fits diverge (fig-6.4's notes): the runs' average reward over their last 10
  minibatches is 0.03-0.82, mean 0.41, and none passes 0.9. Every classifier is then the
  constant prediction, and C-6.1-nonlinear-best fails (0: nothing separates better).
- **Against the median split the table's pattern appears — on the training data only.** With
  the label "average reward above the runs' median" (a split these runs have; not the text's),
  the training accuracies are LDA 65%, QDA 70%, linear logistic regression 62% and the network
  100%, close to the text's 63, 69, 74 and 100 of 100; but stratified 5-fold cross-validation
  gives 52-56% for all four, the majority-class rate of 50% within noise. The network's 100%
  is a fit of 100 points with 141 weights, not a separation the features carry to new
  practices: here the 12 features do not predict how the following RL run does, and a
  training accuracy of 100/100 is what a classifier with more weights than runs can score on
  labels it cannot predict.
"""

#: the text's training accuracies, of 100 (table 6.1)
TEXT = {"LDA": 63, "QDA": 69, "linear logistic regression": 74, "nonlinear logistic regression": 100}
#: the runs the text's accuracies are counted over
TEXT_RUNS = 100


def feature_names() -> List[str]:
    return [f"practice_{f}_{d}" for f in FEATURES for d in range(N_DIMS)]


def classifiers() -> Dict[str, object]:
    """The four classifiers of table 6.1, each standardising the features first."""
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis, QuadraticDiscriminantAnalysis
    from sklearn.linear_model import LogisticRegression
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return {
        "LDA": make_pipeline(StandardScaler(), LinearDiscriminantAnalysis()),
        "QDA": make_pipeline(StandardScaler(), QuadraticDiscriminantAnalysis()),
        "linear logistic regression": make_pipeline(StandardScaler(), LogisticRegression(C=1.0, max_iter=10000)),
        "nonlinear logistic regression": make_pipeline(
            StandardScaler(), MLPClassifier(hidden_layer_sizes=(HIDDEN,), activation="tanh", solver="lbfgs",
                                            alpha=1e-4, max_iter=5000, random_state=0)),
    }


def training_accuracy(model, X: np.ndarray, y: np.ndarray) -> float:
    """Accuracy on the data the model was fitted on. With one class every classifier is the
    constant prediction of it (scikit-learn cannot fit one class): 1.0. NaN when it cannot be
    fitted (QDA with a class of fewer than two runs)."""
    from sklearn.base import clone

    if len(np.unique(y)) < 2:
        return 1.0
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # collinear QDA covariances, lbfgs iteration caps
            fitted = clone(model).fit(X, y)
            return float(np.mean(fitted.predict(X) == y))
    except (ValueError, np.linalg.LinAlgError):
        return float("nan")


def cv_accuracy(model, X: np.ndarray, y: np.ndarray) -> float:
    """Stratified k-fold accuracy (k = 5, or the smaller class's size if it has fewer runs;
    NaN below 2; one class: 1.0, the constant prediction, as :func:`training_accuracy`)."""
    from sklearn.model_selection import StratifiedKFold, cross_val_score

    if len(np.unique(y)) < 2:
        return 1.0
    k = min(CV_FOLDS, int(np.min(np.bincount(y.astype(int), minlength=2))))
    if k < 2:
        return float("nan")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scores = cross_val_score(model, X, y, cv=StratifiedKFold(k, shuffle=True, random_state=0),
                                     error_score=np.nan)
        return float(np.nanmean(scores)) if np.isfinite(scores).any() else float("nan")
    except ValueError:
        return float("nan")


def best_margin(table: np.ndarray) -> float:
    """Nonlinear logistic regression's training accuracy minus the best other one's, on the
    runs of ``table`` (features, then the label, as columns); NaN if it cannot be computed."""
    X, y = table[:, :-1], table[:, -1].astype(int)
    acc = {name: training_accuracy(model, X, y) for name, model in classifiers().items()}
    others = [v for k, v in acc.items() if k != "nonlinear logistic regression" and np.isfinite(v)]
    if not others or not np.isfinite(acc["nonlinear logistic regression"]):
        return float("nan")
    return acc["nonlinear logistic regression"] - max(others)


def dataset(runs, history):
    """(X (n, 12), average reward (n,), label (n,), seeds) from the runs' metrics."""
    from sbrl.report import curves_by_arm

    frame = runs.frame.sort_values("seed")
    X = frame[[f"metrics.{n}" for n in feature_names()]].to_numpy(float)
    steps, values = curves_by_arm(history, "mean_reward")["frvm"]
    late = values[:, steps >= max(1, steps.max() - END + 1)]
    reward = late.mean(axis=1)
    return X, reward, (reward > SUCCESS).astype(int), frame["seed"].to_numpy(int)


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from matplotlib.ticker import MaxNLocator, NullFormatter

    from sbrl.report import PaperNotes, Rendered

    history = runs.metric_history(["mean_reward"])
    X, reward, label, seeds = dataset(runs, history)
    fig, axes = plt.subplots(len(FEATURES), N_DIMS, figsize=(14, 9), sharey=True)
    for i, feature in enumerate(FEATURES):
        for d in range(N_DIMS):
            ax, x = axes[i, d], X[:, i * N_DIMS + d]
            ax.scatter(x[label == 1], reward[label == 1], s=12, color="tab:green", label=f"> {SUCCESS:g}")
            ax.scatter(x[label == 0], reward[label == 0], s=12, color="tab:red", label=f"<= {SUCCESS:g}")
            ax.axhline(SUCCESS, color="grey", linestyle=":", linewidth=1)
            if feature == "pred_var" and np.all(x > 0):
                ax.set_xscale("log")
                ax.xaxis.set_minor_formatter(NullFormatter())
            else:
                ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.tick_params(labelsize=7)
            ax.set_xlabel(f"{FEATURE_LABELS[feature]}, {DIM_LABELS[d]}", fontsize=8)
            if d == 0:
                ax.set_ylabel("average reward")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"fig-6.6: practice features against the average reward of the following fRVM-RL run "
                 f"({runs.profile}, {len(runs)} runs; last {END} minibatches)", fontsize=10)
    fig.tight_layout()
    rows = []
    for name, model in classifiers().items():
        rows.append({"classifier": name, "training_accuracy": training_accuracy(model, X, label),
                     "cv_accuracy": cv_accuracy(model, X, label), "text_of_100": TEXT[name]})
    table = pd.DataFrame(rows)
    data = pd.DataFrame(X, columns=feature_names()).assign(seed=seeds, average_reward=reward, label=label)
    split = None
    if len(reward) >= 2 * CV_FOLDS:
        level = float(np.median(reward))  # the median split: do the features tell the better half?
        halves = (reward > level).astype(int)
        split = (level, pd.DataFrame([{"classifier": name, "training_accuracy": training_accuracy(model, X, halves),
                                       "cv_accuracy": cv_accuracy(model, X, halves)}
                                      for name, model in classifiers().items()]))
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    return Rendered(figure=fig, data=data, claims=claims(X, label, table),
                    notes=notes(runs, reward, label, table, split), paper_notes=paper_notes)


def notes(runs, reward, label, table, split=None) -> str:
    n, k = len(label), int(label.sum())
    majority = max(k, n - k) / n if n else float("nan")

    def pct(v: float) -> str:
        return "—" if not np.isfinite(v) else f"{100 * v:.0f}%"

    lines = ["## These runs", "",
             f"- {n} runs; average reward (greedy, last {END} minibatches) {reward.mean():.3f} (runs "
             f"{reward.min():.3f}–{reward.max():.3f}); label (> {SUCCESS:g}) true in {k} of {n}; majority-class rate "
             f"{pct(majority)}.",
             "", f"| classifier | the text (training, of {TEXT_RUNS}) | training accuracy | stratified {CV_FOLDS}-fold CV "
             "accuracy |",
             "|:--|--:|--:|--:|"]
    for row in table.itertuples(index=False):
        lines.append(f"| {row.classifier} | {row.text_of_100} | {pct(row.training_accuracy)} | {pct(row.cv_accuracy)} |")
    if k in (0, n):
        lines += ["", f"- Every run is on one side of {SUCCESS:g}: one class, nothing to separate; every classifier "
                      f"is the constant prediction of it ({pct(1.0)} above)."]
    if split is not None:
        level, split_table = split
        lines += ["", f"- The features against a label that does split these runs (not the text's; no claim rests on "
                      f"it): average reward above the runs' median, {level:.3f} (majority-class rate 50%):", "",
                  f"| classifier | training accuracy | stratified {CV_FOLDS}-fold CV accuracy |", "|:--|--:|--:|"]
        for row in split_table.itertuples(index=False):
            lines.append(f"| {row.classifier} | {pct(row.training_accuracy)} | {pct(row.cv_accuracy)} |")
    return "\n".join(lines)


def claims(X, label, table) -> list:
    from sbrl.report import Claim, Evidence

    acc = dict(zip(table.classifier, table.training_accuracy))
    measured = ", ".join(f"{k} {'—' if not np.isfinite(v) else f'{100 * v:.0f}/100'}" for k, v in acc.items())
    statement = "nonlinear logistic regression separates successful from failed practices best"
    n, k = len(label), int(label.sum())
    one_class = (f"every one of the {n} runs has mean reward {'above' if k else 'at or below'} {SUCCESS:g}: one "
                 f"class, so every classifier is the constant prediction (100%) and none separates better; "
                 if k in (0, n) else "")
    table_ = np.column_stack([X, label])
    # "Nonlinear logistic regression seems to clearly separate successful cases" (§6.4.2, p. 101; table 6.1:
    # 100/100 against 63, 69, 74): its training accuracy above each of the others'
    evidence = Evidence(
        statistic="nonlinear logistic regression's training accuracy minus the best of LDA's, QDA's and linear logistic "
                  f"regression's, all refitted on each resample of the runs ({N_RESAMPLES} resamples)",
        samples=(table_,), fn=best_margin, n_resamples=N_RESAMPLES)
    return [Claim("C-6.1-nonlinear-best", statement, measured, evidence=evidence,
                  note=one_class + f"label true in {k} of {n} runs; cross-validated accuracies: " + ", ".join(
                      f"{c} {'—' if not np.isfinite(v) else f'{100 * v:.0f}%'}"
                      for c, v in zip(table.classifier, table.cv_accuracy)))]
