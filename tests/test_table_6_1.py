"""Table 6.1's classifiers: what each can separate, and the one-class case."""

from __future__ import annotations

import numpy as np

from experiments import table_6_1 as t


def _xor(n=100, seed=0):
    """12 features; the label is the XOR of the signs of the first two (no linear boundary)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 12))
    return X, ((X[:, 0] > 0) ^ (X[:, 1] > 0)).astype(int)


def test_the_nonlinear_classifier_separates_what_the_linear_ones_cannot():
    X, y = _xor()
    acc = {name: t.training_accuracy(model, X, y) for name, model in t.classifiers().items()}
    assert acc["nonlinear logistic regression"] == 1.0
    assert acc["LDA"] < 0.8 and acc["linear logistic regression"] < 0.8
    assert t.best_margin(np.column_stack([X, y])) > 0


def test_linearly_separable_labels_are_separated_by_every_linear_classifier():
    X, _ = _xor()
    y = (X[:, 0] + X[:, 2] > 0).astype(int)
    for name in ("LDA", "linear logistic regression"):
        assert t.training_accuracy(t.classifiers()[name], X, y) >= 0.95
    cv = t.cv_accuracy(t.classifiers()["linear logistic regression"], X, y)
    assert 0.85 <= cv <= 1.0


def test_one_class_is_the_constant_prediction_and_no_classifier_separates_better():
    X, _ = _xor(20)
    y = np.zeros(20, dtype=int)
    assert all(t.training_accuracy(m, X, y) == 1.0 for m in t.classifiers().values())
    assert t.best_margin(np.column_stack([X, y])) == 0.0
    assert np.isnan(t.cv_accuracy(t.classifiers()["LDA"], X, np.r_[np.zeros(19, int), 1]))  # one run in a class


def test_the_features_are_each_dimensions_rmse_variance_and_log_likelihood():
    names = t.feature_names()
    assert len(names) == 12 and names[0] == "practice_rmse_0" and names[-1] == "practice_log_evidence_3"
