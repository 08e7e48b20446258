"""The comparison report: builds from a small campaign, valid figures, its numbers recomputed independently."""
import re

import numpy as np
import pandas as pd
import pytest
from helpers import table_rows
from oracles import correlation, statistics
from typer.testing import CliRunner

from entryguide.analysis.stats import QUANTITIES, STATISTICS
from entryguide.cli import app
from entryguide.config.parse import config_from_dict, load_config

runner = CliRunner()
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def report_dir(compare_folder):
    return compare_folder


def test_report_files_and_figures_are_valid_pngs(report_dir):
    import matplotlib.image as mpimg

    md = (report_dir / "report.md").read_text()
    html = (report_dir / "report.html").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(figures) == 12
    for name in figures:
        data = (report_dir / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        img = mpimg.imread(report_dir / name)
        assert img.shape[0] > 200 and img.shape[1] > 300
    assert html.count("data:image/png;base64,") == 12  # self-contained
    assert "src='fig" not in html


def _table3(md: str) -> dict[tuple[str, str, str], dict[str, str]]:
    """Table 3 (one table per error, a row per law and error kind) as {(quantity label, law, kind): {header: cell}}."""
    section = md.split("## Monte Carlo statistics (Table 3 layout)")[1].split("\n## ")[0]
    out = {}
    for label in QUANTITIES.values():
        table = section.split(f"**{label}**")[1].split("\n\n")[1]
        lines = [l for l in table.splitlines() if l.startswith("| ") and not l.startswith("|---")]
        header = [c.strip() for c in lines[0].strip("|").split("|")]
        for line in lines[1:]:
            cells = [c.strip() for c in line.strip("|").split("|")]
            out[(label, cells[0], cells[1])] = dict(zip(header, cells))
    return out


def test_report_statistics_equal_those_of_runs_parquet(report_dir):
    """Table 3 (signed and absolute) against the statistics written again from their definitions."""
    md = (report_dir / "report.md").read_text()
    rows = _table3(md)
    runs = pd.read_parquet(report_dir / "runs.parquet")
    for law in ("nussbaum", "hgogl"):
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        for q, label in QUANTITIES.items():
            signed, absolute = statistics(ok[q]), statistics(ok[q].abs())
            for key, stat_label in STATISTICS.items():
                assert rows[(label, law, "signed")][stat_label] == f"{signed[key]:.4f}"
                assert rows[(label, law, "absolute")][stat_label] == f"{absolute[key]:.4f}"
    # the paper's own figures are there, labelled as such
    assert rows[("Downrange error (km)", "nussbaum (paper)", "as printed")]["Maximum"] == "21.5357"
    assert rows[("Altitude error (km)", "hgogl (paper)", "as printed")]["Minimum"] == "0.000311"


def test_report_bounds_section_equals_its_definitions(report_dir):
    """"What bounds the miss": correlation with the floor, residual and excess statistics, unreachable share."""
    md = (report_dir / "report.md").read_text()
    rows = table_rows(md, "What bounds the miss")
    runs = pd.read_parquet(report_dir / "runs.parquet")
    for law in ("nussbaum", "hgogl"):
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        floor = 9.3545 * np.log(ok["density_factor"] * ok["cd_factor"] / ok["mass_factor"])  # reference error 0
        residual = statistics(ok["altitude_error_km"] - floor)
        excess = statistics(ok["downrange_error_km"].abs() - ok["downrange_bound_km"].abs())
        row = rows[law]
        assert row["correlation with the floor"] == f"{correlation(ok['altitude_error_km'], floor):.3f}"
        assert row["altitude error minus floor: mean (km)"] == f"{residual['mean']:.3f}"
        assert row["std (km)"] == f"{residual['std']:.3f}"
        assert row["downrange miss beyond the bound: median (km)"] == f"{excess['median']:.2f}"
        assert row["p90 (km)"] == f"{excess['p90']:.2f}"
        assert row["p99 (km)"] == f"{excess['p99']:.2f}"
        assert row["unreachable draws"] == f"{(ok['downrange_bound_km'] != 0).mean() * 100:.1f} %"
    draws = runs[runs["law"] == "nussbaum"]
    floor_std = statistics(9.3545 * np.log(draws["density_factor"] * draws["cd_factor"] / draws["mass_factor"]))["std"]
    assert f"the floor alone has a standard deviation of {floor_std:.2f} km" in md


def test_report_ablation_is_flown_on_the_campaigns_draws(report_dir):
    """The ablation's default row and its HGOGL row are the campaign's own laws on the same draws (identical
    statistics); gamma_x = 0 keeps X = 0; without safeguards no run survives."""
    md = (report_dir / "report.md").read_text()
    rows = table_rows(md, "Ablation: which part of the paper's law does what")
    runs = pd.read_parquet(report_dir / "runs.parquet")
    default = next(v for k, v in rows.items() if k.startswith("paper's law, default safeguards"))
    for law, row in (("nussbaum", default), ("hgogl", rows["HGOGL"])):
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        assert row["downrange std (km)"] == f"{statistics(ok['downrange_error_km'])['std']:.2f}"
        assert row["altitude std (km)"] == f"{statistics(ok['altitude_error_km'])['std']:.3f}"
        assert row["mean time in saturation (s)"] == f"{ok['saturation_time_s'].mean():.1f}"
        assert row["runs ok"] == f"{len(ok)}/24"
    assert rows["Nussbaum gain replaced by 1 (gamma_x = 0)"]["max abs X"] == "0.0000"
    literal = rows["paper-literal: every safeguard off, dg*/dt by the chain rule"]
    assert literal["runs ok"] == "0/24" and literal["nominal downrange error (m)"] == "non_finite"
    nominal = pd.read_parquet(report_dir / "nominal" / "nussbaum.parquet")
    assert default["nominal downrange error (m)"] == f"{nominal['downrange_error_km'].iloc[-1] * 1e3:.1f}"
    flown = pd.read_parquet(report_dir / "variants" / "ablation.parquet")
    assert len(flown) == 24 * 9 and set(flown["run"]) == set(range(24))


CLAIM_DR = "Downrange errors closer to zero with the proposed law (Table 3, Sec. 5)"
CLAIM_ALT = "Altitude errors closer to zero with the proposed law (Table 3, Sec. 5)"
CLAIM_X = "The Nussbaum gain handles the saturation (Remark 3, Eq. 24)"
CLAIM_SAT = "The proposed law saturates for much shorter than HGOGL (Sec. 5, Fig. 4)"
CLAIM_INTEGRAL = "The integral term is what further removes the uncertainties (Sec. 5)"


def test_report_states_the_claims_with_their_verdicts(report_dir):
    """The campaign's report has the claims table; verdicts on 24 runs are noise, so only their form is checked
    here (the verdict logic is tested on constructed data below)."""
    md = (report_dir / "report.md").read_text()
    rows = table_rows(md, "The paper's claims against this campaign")
    for claim in (CLAIM_DR, CLAIM_ALT, CLAIM_X, CLAIM_SAT, CLAIM_INTEGRAL):
        assert rows[claim]["verdict"] in {"confirmed", "refuted", "not refuted", "refuted: it never acts"}, claim


def _claim_runs(nussbaum_dr, hgogl_dr, nussbaum_alt, hgogl_alt, max_x=0.3, sat=(10.0, 20.0)):
    rows = []
    for law, dr, alt, s, x in (("nussbaum", nussbaum_dr, nussbaum_alt, sat[0], max_x),
                               ("hgogl", hgogl_dr, hgogl_alt, sat[1], 0.0)):
        for run, (d, a) in enumerate(zip(dr, alt)):
            rows.append({"law": law, "run": run, "status": "ok", "downrange_error_km": d, "altitude_error_km": a,
                         "saturation_time_s": s, "max_abs_nussbaum_x": x})
    return pd.DataFrame(rows)


def _verdicts(runs, ablation=None):
    from entryguide.analysis.stats import summary_table
    from entryguide.studies.yan2019.claims import claims_blocks as _claims_blocks

    nominal = {"nussbaum": {"saturation_time_s": 1.0}, "hgogl": {"saturation_time_s": 2.0}}
    blocks = _claims_blocks(runs, summary_table(runs), nominal, ablation, ["nussbaum", "hgogl"])
    table = next(b for b in blocks if b.kind == "table").rows
    return {row[0]: row[1] for row in table[1:]}


SPREAD = [-3.0, 1.0, 4.0, -2.0, 0.5, -1.5]


def test_claim_verdicts_follow_their_rules_on_constructed_campaigns():
    """Errors halved run by run: smaller std and smaller |error| on every pair -> confirmed; doubled -> refuted.
    |X| 0.3 gives N(X) = 0.975 (acts); shorter saturation -> confirmed, longer or equal -> refuted."""
    half = [0.5 * v for v in SPREAD]
    double = [2.0 * v for v in SPREAD]
    better = _verdicts(_claim_runs(half, SPREAD, half, SPREAD, max_x=0.3, sat=(10.0, 20.0)))
    assert better[CLAIM_DR] == "confirmed" and better[CLAIM_ALT] == "confirmed"
    assert better[CLAIM_X] == "not refuted" and better[CLAIM_SAT] == "confirmed"
    assert CLAIM_INTEGRAL not in better  # no ablation flown: not claimed either way
    worse = _verdicts(_claim_runs(double, SPREAD, SPREAD, half, max_x=1e-4, sat=(20.0, 20.0)))
    assert worse[CLAIM_DR] == "refuted" and worse[CLAIM_ALT] == "refuted"
    assert worse[CLAIM_X] == "refuted: it never acts"  # N(1e-4) = 1 + 1e-8
    assert worse[CLAIM_SAT] == "refuted"  # equal is not shorter


def test_closer_to_zero_needs_both_a_smaller_spread_and_smaller_paired_errors():
    """A constant 5 km bias has std 0 < HGOGL's, but a larger |error| on every pair: refuted."""
    biased = [5.0] * len(SPREAD)
    v = _verdicts(_claim_runs(biased, SPREAD, [0.1 * x for x in SPREAD], SPREAD))
    assert v[CLAIM_DR] == "refuted" and v[CLAIM_ALT] == "confirmed"


def test_integral_and_nussbaum_claims_read_the_ablation():
    """Without the integral term the std grows -> confirmed (else refuted); N replaced by 1 flying a different
    campaign means the gain does act even with a small |X|."""
    half = [0.5 * v for v in SPREAD]
    dn = float(np.std(half, ddof=1))
    ablation = [{"key": "no_integral", "downrange_std_km": 3.0 * dn}, {"key": "hgogl", "downrange_std_km": 9.0},
                {"key": "unit_nussbaum", "downrange_std_km": dn}]
    v = _verdicts(_claim_runs(half, SPREAD, half, SPREAD, max_x=1e-4), ablation)
    assert v[CLAIM_INTEGRAL] == "confirmed" and v[CLAIM_X] == "refuted: it never acts"
    ablation[0]["downrange_std_km"] = 0.5 * dn
    ablation[2]["downrange_std_km"] = 2.0 * dn
    v = _verdicts(_claim_runs(half, SPREAD, half, SPREAD, max_x=1e-4), ablation)
    assert v[CLAIM_INTEGRAL] == "refuted" and v[CLAIM_X] == "not refuted"


def test_report_says_what_was_flown_and_how_to_reproduce(report_dir):
    md = (report_dir / "report.md").read_text()
    for text in ("entryguide compare-laws --config", "126.1 km", "723.32 km", "seed 20190425", "step 0.2 s",
                 "uniform", "[-30, 30]", "Paired differences", "Which factor drives the miss",
                 "one power of g~ too many", "The derivative filter is a choice, not a necessity",
                 "The damping-gain cap acts as a larger k"):
        assert text in md, text
    # the saved resolved configuration loads back to exactly what was flown
    flown = config_from_dict({"montecarlo": {"runs": 24, "chunk_size": 8}})
    assert load_config(report_dir / "config.toml") == flown


def test_report_rebuild_is_deterministic_and_flies_nothing(report_dir, monkeypatch):
    import entryguide.flight.reference as ref
    from entryguide.core import loop, loop_plain

    def no_flying(*args, **kwargs):
        raise AssertionError("report must not fly")

    for name in ("fly", "fly_batch"):  # the full loop's entry points
        monkeypatch.setattr(loop, name, no_flying)
    monkeypatch.setattr(loop_plain, "plain_loop", no_flying)  # every law's plain build is made there
    ref._build_reference_cached.cache_clear()
    before = {p.name: p.read_bytes() for p in report_dir.glob("fig*.png")}
    md_before = (report_dir / "report.md").read_text()
    r = runner.invoke(app, ["report", str(report_dir)])
    assert r.exit_code == 0, r.output
    after = {p.name: p.read_bytes() for p in report_dir.glob("fig*.png")}
    assert before == after
    strip = lambda t: t.split("This report was built by")[0]  # noqa: E731
    assert strip((report_dir / "report.md").read_text()) == strip(md_before)


def test_report_of_a_montecarlo_folder_has_its_statistics_and_says_how_to_add_the_nominal(tmp_path):
    out = tmp_path / "mc"
    assert runner.invoke(app, ["montecarlo", "--runs", "6", "--out", str(out), "--no-progress"]).exit_code == 0
    r = runner.invoke(app, ["report", str(out)])
    assert r.exit_code == 0, r.output
    md = (out / "report.md").read_text()
    assert "## Monte Carlo statistics (Table 3 layout)" in md and "fig6_mc_scatter.png" in md
    assert f"entryguide report {out} --fly-nominal" in md  # how to add what is left out
    assert "fig2_drag_velocity.png" not in md and not (out / "fig4_bank_gamma.png").exists()
    assert not (out / "nominal").exists() and (out / "report.html").exists()
    r = runner.invoke(app, ["report", str(out), "--fly-nominal"])
    assert r.exit_code == 0, r.output
    assert (out / "report.html").exists() and (out / "nominal" / "nussbaum.parquet").exists()
    steps = r.stderr.splitlines()  # each long step is said on stderr as it starts
    assert any(s.startswith("nominal flights") for s in steps) and any(s.startswith("ablation") for s in steps)
    assert "nominal flights" not in r.stdout


def test_report_of_an_empty_missing_or_unfinished_folder_exits_2(tmp_path):
    r = runner.invoke(app, ["report", str(tmp_path)])  # report has no --resume: it is not suggested
    assert r.exit_code == 2 and r.output == f"error: {tmp_path} holds no campaign (campaign.json missing)\n"
    assert not list(tmp_path.iterdir())  # nothing written
    r = runner.invoke(app, ["report", str(tmp_path / "nowhere")])
    assert r.exit_code == 2 and r.output == f"error: {tmp_path / 'nowhere'}: no such campaign folder\n"
    out = tmp_path / "mc"
    assert runner.invoke(app, ["montecarlo", "--runs", "2", "--out", str(out), "--no-progress"]).exit_code == 0
    (out / "manifest.json").unlink()  # as after an interruption
    r = runner.invoke(app, ["report", str(out)])
    assert r.exit_code == 2 and f"complete it with: entryguide montecarlo --resume --out {out}" in r.output


def test_variants_fly_on_at_most_variant_runs_draws_paired_with_the_campaign(compare_folder, tmp_path, monkeypatch):
    """A large campaign's report flies the ablation and the tuned gains on its first VARIANT_RUNS draws only,
    says so, and compares them with the campaign's rows of the same draws (not with all of them)."""
    import shutil

    import entryguide
    from entryguide.comparison import variants

    folder = tmp_path / "cmp"
    shutil.copytree(compare_folder, folder)
    shutil.rmtree(folder / "variants")
    monkeypatch.setattr(variants, "VARIANT_RUNS", 10)
    entryguide.build_report(folder, fly_nominal=True)
    md = (folder / "report.md").read_text()
    assert "flown by `compare-laws` on the campaign's first 10 draws" in md
    rows = table_rows(md, "Ablation: which part of the paper's law does what")
    assert rows["HGOGL"]["runs ok"] == "10/10"
    flown = pd.read_parquet(folder / "variants" / "ablation.parquet")
    assert set(flown["run"]) == set(range(10))
    tuned = pd.read_parquet(folder / "variants" / "tuning.parquet")
    assert set(tuned["run"]) == set(range(10))
    runs = pd.read_parquet(folder / "runs.parquet")
    first = runs[(runs["law"] == "nussbaum") & (runs["run"] < 10)]["downrange_error_km"]
    search = md.split("## Equal tuning: every tunable law searched the same way")[1].split("\n## ")[0]
    assert "flown on the first 10 of this campaign's 24 draws" in search
    section = md.split("## Equal tuning: the comparison at other gains")[1].split("\n## ")[0]
    assert "flown on the first 10 of this campaign's 24 draws" in section
    for label, key in (("Average", "mean"), ("Standard deviation", "std")):
        row = next(line for line in section.splitlines() if line.startswith(f"| Downrange error (km): {label} |"))
        assert row.split("|")[2].strip() == f"{statistics(first)[key]:.4f}"  # nussbaum, default gains
