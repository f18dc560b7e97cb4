"""Jensen–Shannon distance: reference values from scipy's own tests, and the NaN it avoids."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.distance import jensenshannon as scipy_js

from analysis.dwell import jensenshannon


def test_reference_values_from_scipy_tests():
    # scipy/spatial/tests/test_distance.py (test_jensenshannon) and R's philentropy::JSD
    assert jensenshannon([1, 0, 0], [0, 1, 0], base=2) == pytest.approx(1.0, abs=1e-15)
    assert jensenshannon([1, 0], [0.5, 0.5], base=None) == pytest.approx(
        0.46450140402245893, abs=1e-15)
    assert jensenshannon([0.1, 0.2, 0.3, 0.4, 0.0], [0.3, 0.3, 0.2, 0.1, 0.1]) == \
        pytest.approx(0.4144720185, abs=1e-10)
    assert jensenshannon([1, 0, 0, 0, 0], np.full(5, 0.2)) == pytest.approx(
        0.7810163551, abs=1e-10)


def test_matches_scipy_on_non_degenerate_rows_vectorised():
    rng = np.random.default_rng(20083)
    p = rng.dirichlet(np.ones(5), size=500)
    q = rng.dirichlet(np.ones(5), size=500)
    p[::7, 2] = 0.0  # zeros on one side only are fine for both
    ours = jensenshannon(p, q)
    theirs = np.array([scipy_js(a, b, base=2) for a, b in zip(p, q, strict=True)])
    assert ours.shape == (500,)
    assert ours.dtype == np.float64
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14)


def test_unnormalised_weights_are_normalised_like_scipy():
    # scipy normalises p and q; durations in seconds work directly.
    assert jensenshannon([2.0, 6.0], [1.0, 1.0]) == pytest.approx(
        scipy_js([2.0, 6.0], [1.0, 1.0], base=2), abs=1e-15)


def test_near_identical_gives_zero_where_scipy_gives_nan():
    # scipy issue 20083: rounding makes the divergence a tiny negative number.
    p = [0.3062274488332743, 0.009783981888877902, 0.14432175592816504,
         0.11456842235875399, 0.42509839099092883]
    q = [0.3062274488332753, 0.009783981888877902, 0.14432175592816504,
         0.11456842235875399, 0.42509839099092883]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.isnan(scipy_js(p, q, base=2))  # the bug this implementation avoids
    ours = jensenshannon(p, q)
    assert np.isfinite(ours) and 0.0 <= ours < 1e-7
    assert jensenshannon(p, p) == 0.0


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (2, 5), elements=st.floats(0, 10, allow_subnormal=False)))
def test_properties_against_scipy(pair):
    p, q = pair
    if p.sum() < 1e-3 or q.sum() < 1e-3:
        return  # an empty distribution has no dwell distribution
    d = float(jensenshannon(p, q))
    assert 0.0 <= d <= 1.0 + 1e-12
    assert d == pytest.approx(float(jensenshannon(q, p)), abs=1e-12)  # symmetric
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = scipy_js(p, q, base=2)
    if np.isfinite(ref):
        assert d == pytest.approx(ref, abs=1e-7)
    else:
        assert d < 1e-6  # scipy's NaN case (issue 20083): identical up to rounding
