"""scikit-learn's `validate_data` for the calls a learner makes once per sample.

Concurrent learning (chapter 5's decomposition) and the online schedules call predict and
partial_fit once per sample; there sklearn's validation of an input that needs no conversion
(dataframe detection, dtype and finiteness checks) took half of a cell's time (Fig. 6.16: 4.4 s
of 9.7). For a plain C-ordered float64 array of the fitted width, finite, on an estimator
fitted without feature names, `validate_data(..., reset=False, dtype=np.float64)` returns the
array itself; these functions return it without the detour and hand every other input
(lists, dataframes, other dtypes, wrong widths, NaN, a first fit) to `validate_data`, so its
conversions and error messages are unchanged.
"""
from __future__ import annotations

import numpy as np
from sklearn.utils.validation import validate_data


def _plain(est, X) -> bool:
    return (type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2 and len(X) > 0
            and X.shape[1] == getattr(est, "n_features_in_", None) and X.flags.c_contiguous
            and not hasattr(est, "feature_names_in_") and np.isfinite(X).all())


def check_X(est, X, **kwargs):
    """validate_data(est, X, reset=False, dtype=np.float64, **kwargs)."""
    if _plain(est, X):
        return X
    return validate_data(est, X, reset=False, dtype=np.float64, **kwargs)


def check_X_y(est, X, y, reset: bool, **kwargs):
    """validate_data(est, X, y, multi_output=True, y_numeric=True, reset=reset,
    dtype=np.float64, **kwargs)."""
    if (not reset and _plain(est, X) and type(y) is np.ndarray and y.dtype == np.float64
            and y.ndim in (1, 2) and len(y) == len(X) and np.isfinite(y).all()
            and len(X) >= kwargs.get("ensure_min_samples", 1)):
        return X, y
    return validate_data(est, X, y, multi_output=True, y_numeric=True, reset=reset,
                         dtype=np.float64, **kwargs)
