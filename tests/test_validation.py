"""The per-sample fast path of learners._validation: the same arrays and errors as sklearn's."""
import numpy as np
import pandas as pd
import pytest

from learners._validation import check_X, check_X_y
from learners.kbm import KBMLeastSquares
from learners.psom import PSOM

RNG = np.random.default_rng(0)
Q = RNG.uniform(-0.5, 0.5, (40, 2))
Y = np.c_[np.sin(Q[:, 0]), np.cos(Q[:, 1])]


@pytest.mark.parametrize("make", [lambda: KBMLeastSquares().fit(Q, Y),
                                  lambda: PSOM(nodes_per_dim=3).partial_fit(Q, Y)])
def test_plain_arrays_pass_untouched_and_everything_else_is_sklearns(make):
    est = make()
    assert check_X(est, Q) is Q
    Xv, yv = check_X_y(est, Q, Y, reset=False)
    assert Xv is Q and yv is Y
    # not plain: converted or refused exactly as validate_data does
    assert np.array_equal(check_X(est, Q.tolist()), Q)
    assert np.array_equal(check_X(est, np.asfortranarray(Q)), Q)
    with pytest.raises(ValueError, match="NaN"):
        check_X(est, np.where(Q > 0.4, np.nan, Q))
    with pytest.raises(ValueError, match="expecting 2 features"):
        check_X(est, Q[:, :1])
    with pytest.raises(ValueError, match="Input y contains infinity"):
        check_X_y(est, Q, np.where(Y > 0.9, np.inf, Y), reset=False)
    with pytest.raises(ValueError, match="inconsistent numbers of samples"):
        check_X_y(est, Q, Y[:-1], reset=False)


def test_feature_names_still_checked():
    est = KBMLeastSquares().fit(pd.DataFrame(Q, columns=["a", "b"]), Y)
    with pytest.warns(UserWarning, match="does not have valid feature names"):
        est.predict(Q)
