"""Equal tuning: the search, its draws, its feasibility rule, and the report section against the stored rows."""
import dataclasses
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from entryguide.cli import app
from entryguide.campaign import campaign_inputs, plan_with
from entryguide.config import ConfigError
from entryguide.dispersions import DispersionModel, draw_columns, sample_draws
from entryguide.io import read_json
from entryguide.model import Config, Setup
from entryguide.simulate import fly_entry
from entryguide.stats import ABS_QUANTITIES, QUANTITIES, STATISTICS
from entryguide.studies.yan2019.tuning import comparison, verdict
from entryguide.tuning import GRIDS, Grid, candidates, choose, flying_score, objective, search, tuning_config
from oracles import percentile, statistics

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
K1_0, K2_0 = 3.0 / 6.5**2, 1.982 / 6.5  # HGOGL's default gains: alpha2/eps0^2, alpha1/eps0 (paper values)


def _synthetic(m_best, r_best):
    """A bowl in (ln m, ln r) with its minimum at (m_best, r_best), 3 km there."""
    return lambda c: 3.0 + (math.log(c.bandwidth_factor / m_best)) ** 2 + (math.log(c.second_factor / r_best)) ** 2


def test_search_finds_the_minimum_of_a_known_objective_and_skips_rejected_points():
    grid = GRIDS["default"]
    cands = candidates("hgogl", Setup(), grid)
    f = _synthetic(2.0, 0.6)  # nearest grid point in (ln m, ln r): (2.25, 0.5); runner-up (1.5, 0.5)
    seen = []

    def score(todo):
        seen.extend(todo)
        return [(f(c), 0, 10) for c in todo]

    best = choose(search(cands, score))
    assert (best.bandwidth_factor, best.second_factor) == (2.25, 0.5)
    # the gains of that point, written again: k1 = m^2 k1_0, k2 = m r k2_0
    assert best.params["k1_per_s2"] == pytest.approx(2.25**2 * K1_0, rel=1e-12)
    assert best.params["k2_per_s"] == pytest.approx(2.25 * 0.5 * K2_0, rel=1e-12)
    # the optimum rejected before flying: not scored, and the runner-up is chosen
    at = next(i for i, c in enumerate(cands) if (c.bandwidth_factor, c.second_factor) == (2.25, 0.5))
    cands[at] = dataclasses.replace(cands[at], reason="rejected by the test")
    seen.clear()
    best = choose(search(cands, score))
    assert all(not c.reason for c in seen) and len(seen) == len(cands) - 1
    assert (best.bandwidth_factor, best.second_factor) == (1.5, 0.5)


def test_a_candidate_that_loses_a_run_is_never_chosen():
    rows = pd.DataFrame({"status": ["ok"] * 19 + ["ground_impact"],
                         "downrange_error_km": [float(v) for v in range(-9, 10)] + [-500.0]})
    value, lost = objective(rows)
    assert lost == 1  # the lost run counts, and its error is not in the percentile
    assert value == pytest.approx(percentile(sorted(abs(v) for v in range(-9, 10)), 95), rel=1e-12)
    cands = candidates("nussbaum", Setup(), Grid((1.0, 2.0), (1.0,)))
    scores = {1.0: (30.0, 0, 20), 2.0: (10.0, 1, 20)}  # the better objective loses a run
    scored = search(cands, lambda todo: [scores[c.bandwidth_factor] for c in todo])
    assert not scored[1].feasible
    assert choose(scored).bandwidth_factor == 1.0
    assert choose([scored[1]]) is None  # nothing feasible: nothing chosen


def test_infeasible_grid_points_are_rejected_before_flying():
    nu = candidates("nussbaum", Setup(), Grid((1.0, 1e-4, 40.0, 60.0), (1.0, 20.0)))
    by = {(c.bandwidth_factor, c.second_factor): c for c in nu}
    assert by[(1.0, 1.0)].reason == ""
    assert "damping_gain_cap_per_s" in by[(1.0, 20.0)].reason  # k + cap = 21.7 1/s > 2.5 / 0.2 s
    assert "nussbaum.eps0: must be in" in by[(1e-4, 1.0)].reason  # eps0 = 65000 s, beyond its range
    # the fast poles of Eq. (23) have |lambda| = 1.7137/eps0 (roots of s^3 + 1.982 s^2 + 3 s + 0.1): at eps0 = 6.5/40 s
    # 10.5 1/s, times 0.2 s = 2.1, kept; at 6.5/60 s 15.8 1/s, 3.2 > 2.5, rejected
    assert by[(40.0, 1.0)].reason == ""
    assert "drag-error pole 15.8 1/s too fast" in by[(60.0, 1.0)].reason
    # HGOGL's poles (damping ratio 0.572 < 1) have |lambda| = m sqrt(k1_0) = 0.26647 m 1/s: 10.7 at m = 40, 16.0 at 60
    hg = candidates("hgogl", Setup(), Grid((1.0, 40.0, 60.0), (1.0,)))
    assert hg[0].reason == "" and hg[1].reason == ""
    assert "drag-error pole 16 1/s too fast" in hg[2].reason


def test_the_tuning_draws_are_not_the_evaluation_draws(config):
    tcfg = tuning_config(config)
    assert (tcfg.montecarlo.runs, tcfg.montecarlo.seed) == (200, 20190426)
    tuning, evaluation = sample_draws(tcfg), sample_draws(config)
    cols = draw_columns(evaluation)
    assert cols == draw_columns(tuning)
    ev = {tuple(r) for r in evaluation[cols].to_numpy()}
    assert not any(tuple(r) in ev for r in tuning[cols].to_numpy())
    assert not set(tuning["seed"]) & set(evaluation["seed"])
    assert tuning_config(plan_with(config, runs=24).config).montecarlo.runs == 24  # at most the campaign's
    with pytest.raises(ConfigError, match="must differ from the evaluation seed"):
        tuning_config(config, seed=config.montecarlo.seed)
    saltelli = plan_with(dataclasses.replace(config, montecarlo=dataclasses.replace(config.montecarlo,
                                                                                     sampling="saltelli")), 768).config
    assert tuning_config(saltelli).montecarlo.sampling == "random"


def test_the_flown_objective_is_the_p95_of_direct_flights(config):
    """Each candidate's objective equals the 95th percentile of |downrange error| of its runs flown one by one
    (fly_entry, the re-fly path), the chosen one is their argmin, and two workers give the same scores."""
    tcfg = tuning_config(config, runs=6)
    base, reference, draws, factors = campaign_inputs(tcfg)
    grid = Grid((1.0, 3.375), (0.5, 1.0))
    model = DispersionModel.of(tcfg)
    oracle = {}
    for law in ("nussbaum", "hgogl"):
        cands = candidates(law, base, grid)
        scored = search(cands, flying_score(base, reference, draws, factors, workers=1))
        assert scored == search(cands, flying_score(base, reference, draws, factors, workers=2))
        for c in scored:
            setup = base.with_law(law, **c.params)
            errors = [abs(fly_entry(setup, law, reference=reference, draws=draws.iloc[[i]][draw_columns(draws)],
                                    model=model).terminal["downrange_error_km"]) for i in range(len(draws))]
            oracle[(law, c.bandwidth_factor, c.second_factor)] = percentile(sorted(errors), 95)
            assert c.runs == 6 and c.n_lost == 0
            assert c.objective_km == pytest.approx(oracle[(law, c.bandwidth_factor, c.second_factor)], rel=1e-9)
        best = min(((m, r) for m in grid.bandwidth for r in grid.second), key=lambda p: oracle[(law, *p)])
        chosen = choose(scored)
        assert (chosen.bandwidth_factor, chosen.second_factor) == best


def _frame(law_errors: dict) -> pd.DataFrame:
    rows = []
    for law, (dr, alt) in law_errors.items():
        for i, (d, a) in enumerate(zip(dr, alt)):
            rows.append({"law": law, "run": i, "status": "ok", "downrange_error_km": d, "altitude_error_km": a})
    return pd.DataFrame(rows)


def test_the_verdict_sentence_follows_the_numbers():
    rng = np.random.default_rng(1)
    small, large = rng.normal(0, 5, 50), rng.normal(0, 20, 50)
    alt = rng.normal(0, 1, 50)
    holds = _frame({"nussbaum": (small, alt), "hgogl": (large, alt)})
    reversed_ = _frame({"nussbaum": (large, alt), "hgogl": (small, alt)})
    same = _frame({"nussbaum": (small, alt), "hgogl": (small[::-1], alt)})
    assert "(its law beats HGOGL in downrange) holds (at the default gains it holds)" in \
        verdict(comparison(holds, holds))
    assert ") is reversed (at the default gains it holds)" in verdict(comparison(holds, reversed_))
    assert ") is not resolved (at the default gains it is reversed)" in verdict(comparison(reversed_, same))
    # a smaller spread around a large bias is not a smaller miss: std smaller, paired |error| larger
    biased = _frame({"nussbaum": (30.0 + small / 5.0, alt), "hgogl": (small, alt)})
    assert ") is not resolved (at the default gains it holds)" in verdict(comparison(holds, biased))
    text = verdict(comparison(holds, reversed_))
    assert f"downrange std {statistics(large)['std']:.2f} km against HGOGL's {statistics(small)['std']:.2f} km" in text
    assert f"in {np.mean(np.abs(large) < np.abs(small)) * 100:.1f} % of the paired runs" in text


# ------------------------------------------------------ through compare-laws --

@pytest.fixture(scope="module")
def tuned_dir(compare_folder):
    return compare_folder


def _section_tables(md: str, heading: str) -> list[list[list[str]]]:
    section = md.split(f"## {heading}")[1].split("\n## ")[0]
    out = []
    for t in section.split("\n\n"):
        if t.startswith("| "):
            lines = [l for l in t.splitlines() if not l.startswith("|---")]
            out.append([[c.strip() for c in l.strip("|").split("|")] for l in lines])
    return out


def test_report_section_equals_the_statistics_of_the_stored_rows(tuned_dir):
    md = (tuned_dir / "report.md").read_text()
    heading = "Equal tuning: the comparison at other gains"
    gains_table, _, _, side = _section_tables(md, heading)
    runs = pd.read_parquet(tuned_dir / "runs.parquet")
    flown = pd.read_parquet(tuned_dir / "variants" / "tuning.parquet")
    search_record = read_json(tuned_dir / "variants" / "tuning.json")
    assert (search_record["seed"], search_record["evaluation_seed"], search_record["runs"]) == (20190426, 20190425, 24)
    assert "not on the evaluation draws of this campaign (seed 20190425)" in md
    assert sorted(flown["variant"].unique()) == ["tuned_hgogl", "tuned_nussbaum"]
    header, *body = side
    rows = {r[0]: dict(zip(header, r)) for r in body}
    settings = {"default": runs, "tuned": flown}
    for setting, frame in settings.items():
        for law in ("nussbaum", "hgogl"):
            col = f"{law}, {setting} gains"
            ok = frame[(frame["law"] == law) & (frame["status"] == "ok")]
            assert set(frame.loc[frame["law"] == law, "run"]) == set(range(24))
            for q, label in QUANTITIES.items():
                for values, lab in ((ok[q], label), (ok[q].abs(), ABS_QUANTITIES["abs_" + q])):
                    s = statistics(values)
                    for key in ("min", "max", "mean", "std"):
                        assert rows[f"{lab}: {STATISTICS[key]}"][col] == f"{s[key]:.4f}", (col, lab, key)
            other = frame[(frame["law"] != law)].set_index("run")
            mine = frame[frame["law"] == law].set_index("run")
            share = np.mean(mine["downrange_error_km"].abs() < other.loc[mine.index, "downrange_error_km"].abs())
            assert rows["smaller absolute downrange error than the other law (share of paired runs)"][col] == \
                f"{share:.3f}"
    # the tuned gains are the stored candidate with the smallest objective among those that lost no run
    for law, row in zip(("nussbaum", "hgogl"), gains_table[1:]):
        cands = [c for c in search_record["candidates"] if c["law"] == law and c["runs"] and not c["reason"]
                 and c["n_lost"] == 0]
        best = min(cands, key=lambda c: c["objective_km"])
        assert row[0] == law and row[6] == f"{best['objective_km']:.2f}"
        text = (f"k1 {best['params']['k1_per_s2']:.4g} 1/s^2, k2 {best['params']['k2_per_s']:.4g} 1/s" if law == "hgogl"
                else f"eps0 {best['params']['eps0']:.4g} s, k {best['params']['k']:.4g} 1/s")
        assert row[3] == text
        # and the stored tuned rows are those gains flown on the evaluation draws: run 5, flown again directly
        config = plan_with(Config(), runs=24).config
        setup, reference, draws, _ = campaign_inputs(config)
        t = fly_entry(setup.with_law(law, **best["params"]), law, reference=reference,
                      draws=draws.iloc[[5]][draw_columns(draws)], model=DispersionModel.of(config)).terminal
        stored = flown[(flown["variant"] == f"tuned_{law}") & (flown["run"] == 5)].iloc[0]
        assert stored["downrange_error_km"] == t["downrange_error_km"]
    sentence = next(p for p in md.split(f"## {heading}")[1].split("\n\n") if p.startswith("With both laws tuned"))
    n, h = (flown[flown["law"] == law].set_index("run")["downrange_error_km"] for law in ("nussbaum", "hgogl"))
    assert f"downrange std {statistics(n)['std']:.2f} km against HGOGL's {statistics(h)['std']:.2f} km" in sentence
    diff = (n.abs() - h.abs()).to_numpy()
    assert f"difference of {statistics(diff)['mean']:+.2f} km" in sentence
    # the claims table carries the verdict at equal tuning, from the same rows
    claims = md.split("## The paper's claims against this campaign")[1].split("\n## ")[0]
    claim = next(line for line in claims.splitlines()
                 if line.startswith("| The proposed law beats HGOGL in downrange because of the law"))
    from scipy import stats as st

    # the ordering rule (tuning.ordering), written again: smaller std and a 95 % t interval of the paired mean
    # |error| difference below 0
    ci_high = diff.mean() + st.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
    holds = statistics(n)["std"] < statistics(h)["std"] and ci_high < 0
    assert ("| confirmed at equal tuning |" if holds else "| not resolved at equal tuning |") in claim
    assert f"downrange std {statistics(n)['std']:.2f} km against {statistics(h)['std']:.2f} km" in claim
    assert f"in {np.mean(n.abs() < h.abs()) * 100:.1f} % of the paired runs" in claim


def test_report_rebuild_keeps_the_section_and_flies_nothing(tuned_dir, monkeypatch):
    import entryguide.simulate as sim

    def no_flying(*args, **kwargs):
        raise AssertionError("report must not fly")

    monkeypatch.setattr(sim, "fly_batch", no_flying)
    before = (tuned_dir / "report.md").read_text().split("## Equal tuning")[1].split("\n## ")[0]
    r = runner.invoke(app, ["report", str(tuned_dir)])
    assert r.exit_code == 0, r.output
    assert (tuned_dir / "report.md").read_text().split("## Equal tuning")[1].split("\n## ")[0] == before


@pytest.mark.slow
def test_the_script_runs_the_procedure_of_compare_laws(tuned_dir):
    """scripts/tune_gains.py on the same campaign prints the gains compare-laws stored (one procedure)."""
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "tune_gains.py"), "--config",
                          str(tuned_dir.parent / "c.toml"), "--workers", "1"], capture_output=True, text=True,
                         check=True).stdout
    md = (tuned_dir / "report.md").read_text()
    gains_md = _section_tables(md, "Equal tuning: the comparison at other gains")[0]
    for row in gains_md[1:]:
        assert "| " + " | ".join(row[:8]) + " |" in out  # the script's table has no nominal column
    assert re.search(r"ordering \(its law beats HGOGL in downrange\) (holds|is reversed|is not resolved)", out)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "tune_gains.py"), "--seed", "20190425", "--runs", "2",
                        "--eval-runs", "2"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "error: --seed: the tuning seed must differ from the evaluation seed 20190425 (never tune on the evaluation "
        "draws)"]
