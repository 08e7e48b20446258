"""Tail percentiles and their order-statistic confidence intervals (entryguide.analysis.stats)."""
import math

import numpy as np
import pytest

from entryguide.analysis.stats import (
    binomial_cdf,
    percentile_interval,
    runs_for_closed_interval,
    tail_text,
    tails,
    tails_note,
)


def test_median_interval_of_twenty_is_the_sixth_to_the_fifteenth_value():
    # Conover, Practical Nonparametric Statistics: n = 20, 95 %: (x_(6), x_(15)) for the median
    values = np.random.default_rng(3).permutation(np.arange(1.0, 21.0))
    assert percentile_interval(values, 50.0) == (6.0, 15.0)


def _binom_cdf(n, p):
    """[P(B <= k) for k = 0..n], B ~ Binomial(n, p), written again from its definition (log-space terms)."""
    log = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1)
           + (i * math.log(p) if i else 0.0) + ((n - i) * math.log1p(-p) if n - i else 0.0) for i in range(n + 1)]
    cdf, total = [], 0.0
    for term in log:
        total += math.exp(term)
        cdf.append(total)
    return cdf


@pytest.mark.parametrize("n, percent", [(50, 10.0), (200, 99.0), (1000, 0.135), (1000, 99.865), (37, 62.5)])
def test_interval_ends_are_the_order_statistics_the_binomial_gives(n, percent):
    cdf = _binom_cdf(n, percent / 100.0)
    r = next(k for k in range(n + 1) if cdf[k] >= 0.025)
    s = next(k for k in range(n + 1) if cdf[k] >= 0.975) + 1
    values = np.arange(1.0, n + 1.0)  # the i-th order statistic is i
    lo, hi = percentile_interval(values, percent)
    assert lo == (float(r) if r >= 1 else -math.inf)
    assert hi == (float(s) if s <= n else math.inf)


def test_a_thousand_runs_do_not_pin_the_upper_three_sigma_point():
    t = tails(np.random.default_rng(1).normal(size=1000))
    assert t["p99865_ci_high"] == math.inf and math.isfinite(t["p99865_ci_low"])
    assert t["p00135_ci_low"] == -math.inf
    assert t["p99_ci_low"] < t["p99"] < t["p99_ci_high"] < math.inf


def test_intervals_cover_the_true_percentile_at_least_at_their_level():
    rng = np.random.default_rng(7)
    true_p90 = 1.2815515655446004  # standard normal 90th percentile
    hits = 0
    trials = 400
    for _ in range(trials):
        lo, hi = percentile_interval(rng.normal(size=100), 90.0)
        hits += lo <= true_p90 <= hi
    # conservative intervals: coverage >= 95 % (3 binomial sigmas of slack for the simulation)
    assert hits / trials >= 0.95 - 3 * math.sqrt(0.95 * 0.05 / trials)


@pytest.mark.parametrize("n, p", [(30, 0.3), (1000, 0.00135), (2000, 0.5), (5000, 0.99)])
def test_binomial_cdf_is_the_definition_over_the_window_that_carries_the_mass(n, p):
    first, cdf = binomial_cdf(n, p)
    ref = _binom_cdf(n, p)
    np.testing.assert_allclose(cdf, ref[first:first + len(cdf)], rtol=1e-11, atol=1e-300)
    assert abs(cdf[-1] - 1.0) < 1e-10  # nothing of the mass is left out above the window (lgamma rounding: 1e-11)
    assert first == 0 or ref[first - 1] < 1e-290  # nor below it


@pytest.mark.parametrize("percent", [99.865, 0.135, 99.0, 1.0, 90.0])
def test_the_runs_that_pin_a_percentile_are_where_no_end_falls_beyond_the_sample(percent):
    # closed form: the upper end is inside the sample once P(all n below q) = p^n <= alpha/2, the lower end once
    # (1 - p)^n < alpha/2 (strict: r is the smallest k with P(B <= k) >= alpha/2 and must be at least 1)
    p, half_alpha = percent / 100.0, 0.025
    upper = math.ceil(math.log(half_alpha) / math.log(p))
    lower = math.floor(math.log(half_alpha) / math.log1p(-p)) + 1
    need = max(upper, lower)
    assert runs_for_closed_interval(percent) == need
    assert (percent != 99.865) or need == 2731  # the 3-sigma high needs 2731 runs (1000 do not pin it)
    for n, closed in ((need, True), (need - 1, False)):
        low, high = percentile_interval(np.arange(float(n)), percent)
        assert (math.isfinite(low) and math.isfinite(high)) == closed, n


def test_an_open_interval_gives_no_point_value_and_says_how_many_runs_it_needs():
    v = np.random.default_rng(5).standard_normal(200)
    t = tails(v)
    assert math.isnan(t["p99865"]) and t["p99865_ci_high"] == math.inf and math.isnan(t["p00135"])
    assert t["p99_ci_high"] == math.inf and t["p99"] == np.percentile(v, 99.0)  # open too (0.99^200 = 0.134), but
    # the 99th is Table 3's sample percentile as well: given, its interval saying the upper end is open
    assert tail_text(t, "p99865") == "needs at least 2731 runs" and tail_text(t, "p00135") == "needs at least 2731 runs"
    assert tail_text(t, "p99").endswith(", above the sample]")
    assert "these 200 runs do not pin them, and where they do not, the runs they need are given" in tails_note(200)
    assert "3000 runs pin them" in tails_note(3000)
