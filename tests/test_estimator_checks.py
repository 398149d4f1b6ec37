"""Every RVM estimator passes scikit-learn's estimator checks (fit/predict conventions,
input validation, cloning, pickling, no state change on predict, ...)."""

import warnings

from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.estimator_checks import parametrize_with_checks

from sbrl.fa import RVM, FixedBasisRVM, MultiOutputRVM, OnlineRVM


@parametrize_with_checks([RVM(), RVM(n_init=3), FixedBasisRVM(), OnlineRVM(), MultiOutputRVM()])
def test_sklearn_estimator_checks(estimator, check):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        check(estimator)
