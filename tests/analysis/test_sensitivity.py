"""Global sensitivity: Sobol indices of a Saltelli campaign, regression measures otherwise."""
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from entryguide.analysis.sensitivity import correlation_ratio, regression_indices, sobol_indices
from entryguide.cli import app
from entryguide.config.parse import config_from_dict
from entryguide.flight.dispersions import unit_draws


def _fake_runs(config, y_of_u):
    u, _ = unit_draws(config.montecarlo, 4)
    y = y_of_u(u)
    return pd.DataFrame({"law": "hgogl", "run": np.arange(len(y)), "downrange_error_km": y,
                         "altitude_error_km": u[:, 2], "crossrange_km": 0.5 * u[:, 3] + u[:, 0]})


def test_sobol_indices_of_a_linear_function_are_its_variance_shares():
    """y = 3 u0 + u1 on uniform inputs: S1 = ST = 9/10, 1/10, 0, 0 (written out by hand)."""
    cfg = config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 4096 * 6}})
    table = sobol_indices(cfg, _fake_runs(cfg, lambda u: 3.0 * u[:, 0] + u[:, 1]), "hgogl")
    dr = table[table["output"] == "downrange"].set_index("input")
    for name, share in (("mass", 0.9), ("density", 0.1), ("cl", 0.0), ("cd", 0.0)):
        assert dr.loc[name, "first_order"] == pytest.approx(share, abs=0.02)
        assert dr.loc[name, "total"] == pytest.approx(share, abs=0.02)
        assert dr.loc[name, "first_order_ci95"] < 0.05
    cr = table[table["output"] == "crossrange"].set_index("input")  # 0.5 u3 + u0: 0.8 and 0.2
    assert cr.loc["mass", "total"] == pytest.approx(0.8, abs=0.02) and cr.loc["cd", "total"] == pytest.approx(0.2, abs=0.02)


def test_sobol_total_index_sees_an_interaction_the_first_order_does_not():
    """y = (u0 - 1/2)(u1 - 1/2): all of the variance is interaction (S1 = 0, ST = 1 for both)."""
    cfg = config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 4096 * 6}})
    table = sobol_indices(cfg, _fake_runs(cfg, lambda u: (u[:, 0] - 0.5) * (u[:, 1] - 0.5)), "hgogl")
    dr = table[table["output"] == "downrange"].set_index("input")
    assert abs(dr.loc["mass", "first_order"]) < 0.05 and dr.loc["mass", "total"] == pytest.approx(1.0, abs=0.05)


def test_regression_measures_rank_a_linear_driver_and_ignore_an_unrelated_input():
    rng = np.random.default_rng(3)
    n = 2000
    runs = pd.DataFrame({"law": "hgogl", "run": np.arange(n), "mass_factor": rng.uniform(0.95, 1.05, n),
                         "density_factor": rng.uniform(0.8, 1.2, n), "cl_factor": rng.uniform(0.7, 1.3, n),
                         "cd_factor": rng.uniform(0.7, 1.3, n)})
    noise = rng.normal(0, 1, n)
    runs["downrange_error_km"] = 40.0 * runs["cd_factor"] + noise
    runs["altitude_error_km"] = runs["density_factor"] ** 2
    runs["crossrange_km"] = noise
    table = regression_indices(config_from_dict({}), runs, "hgogl").set_index(["output", "input"])
    expected_src = 40.0 * runs["cd_factor"].std(ddof=0) / runs["downrange_error_km"].std(ddof=0)
    assert table.loc[("downrange", "cd"), "src"] == pytest.approx(expected_src, rel=0.02)
    assert abs(table.loc[("downrange", "mass"), "src"]) < 0.05
    assert table.loc[("downrange", "cd"), "correlation_ratio"] == pytest.approx(expected_src**2, abs=0.03)
    assert table.loc[("downrange", "mass"), "correlation_ratio"] < 0.01  # bias-corrected: about 0
    assert table.loc[("altitude", "density"), "linear_r2"] > 0.99


def test_correlation_ratio_of_a_step_is_its_variance_share():
    x = np.linspace(0, 1, 10000)
    y = np.where(x > 0.5, 1.0, 0.0)  # explained entirely by x, nonlinearly
    assert correlation_ratio(x, y) == pytest.approx(1.0, abs=0.01)
    # with as many bins as runs every input explains everything: no value, not a division by zero
    assert np.isnan(correlation_ratio(np.arange(4.0), np.array([0.0, 1.0, 0.0, 2.0]), bins=4))


@pytest.mark.slow
def test_sensitivity_command_on_a_saltelli_campaign_ranks_cd_first_for_downrange(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[montecarlo]\nsampling = "saltelli"\nruns = 384\nlaws = ["nussbaum"]\n')
    runner = CliRunner()
    r = runner.invoke(app, ["montecarlo", "--config", str(cfg), "--out", str(tmp_path / "s"), "--no-progress"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["sensitivity", str(tmp_path / "s")])
    assert r.exit_code == 0, r.output
    table = pd.read_csv(tmp_path / "s" / "sensitivity.csv")
    dr = table[table["output"] == "downrange"].sort_values("total", ascending=False)
    assert dr["input"].iloc[0] == "cd"  # C_D drives the downrange miss on Table 2
    assert "Sobol indices" in (tmp_path / "s" / "sensitivity.md").read_text()
    # the report of a Saltelli campaign ranks by the same Sobol indices
    r = runner.invoke(app, ["report", str(tmp_path / "s"), "--fly-nominal"])
    assert r.exit_code == 0, r.output
    md = (tmp_path / "s" / "report.md").read_text()
    assert "First-order and total Sobol indices" in md
    row = next(line for line in md.splitlines() if "| downrange |" in line and "| Sobol |" in line)
    top = dr.iloc[0]
    assert row.split("|")[4].strip().startswith(f"cd S1 {top['first_order']:.2f}, ST {top['total']:.2f}")


def _linear_design(n_base, a, seed=11):
    """A Saltelli design over len(a) uniform inputs (SALib's layout) and y = sum a_i x_i on it."""
    from SALib.sample import sobol as saltelli

    d = len(a)
    problem = {"num_vars": d, "names": [f"x{j}" for j in range(d)], "bounds": [[0.0, 1.0]] * d}
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        x = saltelli.sample(problem, n_base, calc_second_order=False, scramble=True, seed=seed)
    return problem, x @ np.asarray(a, float)


def test_sobol_table_recovers_linear_indices_and_calls_them_resolved_at_large_n():
    """y = x0 + 0.8 x1 + 0 x2 + 0 x3 on uniform inputs: S1 = ST = a_i^2 / sum a^2 = 0.61, 0.39, 0, 0 (uniform
    variances cancel).  At N = 4096: recovered within their intervals, the nonzero ones neither span zero nor
    moved since N/2, the zero ones span zero, the ranking (x0 over x1) resolved."""
    from entryguide.analysis.sensitivity import sobol_table

    a = np.array([1.0, 0.8, 0.0, 0.0])
    share = a**2 / np.sum(a**2)
    problem, y = _linear_design(4096, a)
    t = sobol_table(problem, y, seed=3).set_index("input")
    for j, name in enumerate(problem["names"]):
        assert t.loc[name, "first_order"] == pytest.approx(share[j], abs=max(0.02, 1.5 * t.loc[name, "first_order_ci95"]))
        assert t.loc[name, "total"] == pytest.approx(share[j], abs=max(0.02, 1.5 * t.loc[name, "total_ci95"]))
    for name in ("x0", "x1"):
        assert not t.loc[name, "first_order_spans_zero"] and not t.loc[name, "total_spans_zero"]
        assert not t.loc[name, "first_order_moved"] and not t.loc[name, "total_moved"]
    assert t.loc["x2", "total_spans_zero"] or t.loc["x2", "total"] < 1e-3
    assert t["ranking_resolved"].all() and t.loc["x0", "rank"] == 1 and t.loc["x1", "rank"] == 2
    assert (t["n_base"] == 4096).all()


def test_sobol_table_at_half_n_is_the_first_half_of_the_design():
    """The N/2 values equal SALib's indices of the first N/2 blocks analysed on their own, and that first
    half is itself SALib's design of N/2 points (the Sobol sequence's prefix)."""
    from SALib.analyze import sobol

    from entryguide.analysis.sensitivity import sobol_table

    a = [1.0, 0.5, 0.25, 0.0]
    problem, y = _linear_design(256, a)
    half_problem, y_half = _linear_design(128, a)
    np.testing.assert_array_equal(y[:128 * 6], y_half)
    t = sobol_table(problem, y, seed=3)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sobol.analyze(problem, y_half, calc_second_order=False, seed=3)
    np.testing.assert_allclose(t["first_order_at_half_n"], res["S1"], rtol=1e-12)
    np.testing.assert_allclose(t["total_at_half_n"], res["ST"], rtol=1e-12)


def test_sobol_table_flags_what_a_tiny_design_cannot_resolve():
    """y = x0 + 0.9 x1 at N = 8: the two leading totals (0.55 and 0.45) cannot be told apart (ranking not
    resolved; measured: x1 ranked above x0), and an index of an input that matters is flagged as spanning
    zero or not converged (measured: x0's first order, 0.15 +- 0.44)."""
    from entryguide.analysis.sensitivity import markdown, sobol_table

    problem, y = _linear_design(8, [1.0, 0.9, 0.0, 0.0])
    t = sobol_table(problem, y, seed=3)
    assert not t["ranking_resolved"].any()
    flagged = t["first_order_spans_zero"] | t["first_order_moved"] | t["total_spans_zero"] | t["total_moved"]
    assert flagged[t["input"].isin(["x0", "x1"])].any()
    table = t.assign(law="hgogl", output="downrange", method="Sobol", runs_not_ok=0)
    assert "Ranking **not resolved**" in markdown(table)


def test_first_orders_above_their_totals_or_summing_above_one_are_called_not_converged(monkeypatch):
    """Exact indices have S_i <= S_Ti and sum S_i <= 1: estimates that break either are flagged (the issue's
    campaign: density 0.284 > 0.248, sum 1.22).  SALib's estimates are replaced by those numbers."""
    from entryguide.analysis import sensitivity

    est = {"S1": np.array([0.284, 0.55, 0.3, 0.086]), "S1_conf": np.full(4, 0.05),
           "ST": np.array([0.248, 0.6, 0.35, 0.1]), "ST_conf": np.full(4, 0.05)}
    monkeypatch.setattr(sensitivity, "_sobol", lambda problem, y, seed: est)
    problem = {"num_vars": 4, "names": ["density", "cd", "cl", "mass"], "bounds": [[0.0, 1.0]] * 4}
    t = sensitivity.sobol_table(problem, np.zeros(6 * 8), seed=0)
    assert t["first_order_above_total"].tolist() == [True, False, False, False]
    assert t["first_order_sum_above_one"].all()  # 1.22
    text = sensitivity.markdown(t.assign(law="hgogl", output="downrange", method="Sobol", runs_not_ok=0))
    assert "| density | 0.284 +- 0.050" in text and "first order above total |" in text
    assert "**Not converged**: first order above total for density and first orders summing above 1" in text
    est.update(S1=np.array([0.2, 0.5, 0.2, 0.05]))  # below the totals, sum 0.95: no flag
    t = sensitivity.sobol_table(problem, np.zeros(6 * 8), seed=0)
    assert not t["first_order_above_total"].any() and not t["first_order_sum_above_one"].any()
    assert "Not converged" not in sensitivity.markdown(t.assign(law="hgogl", output="downrange", method="Sobol",
                                                                 runs_not_ok=0))
