"""Campaigns: sampling, pairing, determinism across workers, resume, faults, summaries."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from oracles import statistics
from scipy import stats

from entryguide.campaign.plan import plan_with
from entryguide.campaign.run import run_campaign
from entryguide.campaign.store import part_path
from entryguide.config.model import Dispersion, MonteCarlo
from entryguide.config.parse import config_from_dict, load_config
from entryguide.errors import CampaignError
from entryguide.flight.dispersions import sample_draws as sample_factors
from entryguide.flight.dispersions import unit_draws as _unit_draws
from entryguide.flight.dispersions import values_from_unit as factors_from_unit
from entryguide.io import read_parquet

FACTORS = ["mass_factor", "density_factor", "cl_factor", "cd_factor"]


def small_config(runs=40, chunk=10, **mc):
    return config_from_dict({"montecarlo": {"runs": runs, "chunk_size": chunk, **mc}})


def _run(tmp_path, name, config, workers, **kw):
    return run_campaign(plan_with(config, **kw), tmp_path / name, workers=workers, progress=False)


# ------------------------------------------------------------------ sampling --

def test_table2_draws_respect_bounds_and_are_uniform():
    df = sample_factors(small_config(runs=4000))
    for col, half in zip(FACTORS, (0.05, 0.20, 0.30, 0.30)):
        x = df[col].to_numpy()
        assert x.min() >= 1 - half and x.max() <= 1 + half
        assert stats.kstest((x - (1 - half)) / (2 * half), "uniform").pvalue > 1e-3


def test_truncated_normal_is_truly_truncated_not_clipped():
    d = Dispersion("truncnormal", low_pct=-10.0, high_pct=15.0, mean_pct=0.0, sigma_pct=10.0)
    u, _ = _unit_draws(MonteCarlo(runs=20000, seed=3), 1)
    f = factors_from_unit(u[:, 0], d)
    assert f.min() >= 0.90 and f.max() <= 1.15
    # clipping would pile mass on the bounds; truncation does not
    assert np.mean(f < 0.9005) < 0.002 and np.mean(f > 1.1495) < 0.002
    ref = stats.truncnorm(-1.0, 1.5, loc=0.0, scale=10.0)
    assert stats.kstest((f - 1.0) * 100.0, ref.cdf).pvalue > 1e-3


def test_normal_dispersion_matches_its_moments():
    d = Dispersion("normal", mean_pct=2.0, sigma_pct=5.0)
    u, _ = _unit_draws(MonteCarlo(runs=20000, seed=4), 1)
    f = factors_from_unit(u[:, 0], d)
    assert f.mean() == pytest.approx(1.02, abs=0.002) and f.std() == pytest.approx(0.05, rel=0.03)


def test_latin_hypercube_has_one_draw_per_stratum():
    u, seeds = _unit_draws(MonteCarlo(runs=64, seed=5, sampling="lhs"), 4)
    for j in range(4):
        assert sorted(np.floor(u[:, j] * 64).astype(int)) == list(range(64))
    assert (seeds == 5).all()


def test_sobol_draws_are_a_balanced_net_in_range():
    """Oracle: the defining property of a (scrambled) Sobol design, not a second draw.  Its first 64 points
    put exactly one point in each 1/64 stratum of every dimension, and the first two dimensions form a
    (0, 6, 2)-net: one point in each of the 8 x 8 boxes.  A seed changes the design (the pinned draws are in
    tests/test_golden.py)."""
    a, seeds = _unit_draws(MonteCarlo(runs=64, seed=6, sampling="sobol"), 4)
    assert a.shape == (64, 4) and a.min() > 0 and a.max() < 1 and (seeds == 6).all()
    for j in range(4):
        assert sorted(np.floor(a[:, j] * 64).astype(int)) == list(range(64)), j
    boxes = np.floor(a[:, 0] * 8).astype(int) * 8 + np.floor(a[:, 1] * 8).astype(int)
    assert sorted(boxes) == list(range(64))
    other, _ = _unit_draws(MonteCarlo(runs=64, seed=7, sampling="sobol"), 4)
    assert not np.allclose(a, other)


def test_per_run_seed_reproduces_the_draw_and_does_not_depend_on_run_count():
    small = sample_factors(small_config(runs=10))
    large = sample_factors(small_config(runs=30))
    pd.testing.assert_frame_equal(small, large.iloc[:10])
    seed = int(small["seed"].iloc[7])
    u = np.random.default_rng(np.uint64(seed)).random(4)
    assert small["mass_factor"].iloc[7] == pytest.approx(0.95 + 0.10 * u[0], rel=1e-15)


# ---------------------------------------------------------------- execution --

@pytest.fixture(scope="module")
def baseline(default_campaign):
    """The default 40-run campaign (tests/conftest.py: small_config() flown by one worker, once per session)."""
    return default_campaign


def test_laws_fly_the_same_draws(baseline):
    runs = baseline.runs
    a = runs[runs["law"] == "nussbaum"].set_index("run")[FACTORS]
    b = runs[runs["law"] == "hgogl"].set_index("run")[FACTORS]
    pd.testing.assert_frame_equal(a, b)
    assert not np.array_equal(
        runs[runs["law"] == "nussbaum"]["downrange_error_km"], runs[runs["law"] == "hgogl"]["downrange_error_km"]
    )


def test_results_identical_whatever_the_worker_count(tmp_path, baseline):
    two = _run(tmp_path, "w2", small_config(), workers=2)
    pd.testing.assert_frame_equal(baseline.runs, two.runs)
    pd.testing.assert_frame_equal(baseline.summary, two.summary)


def test_outputs_and_summary_equal_statistics_of_runs_parquet(baseline):
    """summary.csv against the statistics written again from their definitions, the bound columns
    against their definitions (its pinned values are in tests/test_golden.py)."""
    folder = baseline.folder
    runs = read_parquet(folder / "runs.parquet")
    required = {"law", "run", "seed", *FACTORS, "status", "t_final_s", "h_final_km", "downrange_km",
                "downrange_error_km", "altitude_error_km", "crossrange_km", "saturation_time_s",
                "max_abs_drag_error_ms2", "altitude_floor_km", "downrange_lift_up_km", "lift_up_status",
                "downrange_lift_down_km", "lift_down_status", "downrange_bound_km", "downrange_excess_km",
                "altitude_residual_km", "downrange_loop_reach_km", "downrange_beyond_loop_reach_km", "along_track_miss_km",
                "miss_distance_km", "deploy_cause", "temperature_final_k"}
    assert required <= set(runs.columns)
    assert len(runs) == 80 and not runs.duplicated(["law", "run"]).any()
    # bound columns from their definitions (entryguide.flight.bounds), and the same for both laws (one per draw)
    hs_km = 9.3545
    floor = hs_km * np.log(runs["density_factor"] * runs["cd_factor"] / runs["mass_factor"])
    np.testing.assert_allclose(runs["altitude_floor_km"], floor, rtol=0, atol=1e-12)  # reference error 0 (pinned)
    up, down = runs["downrange_lift_up_km"], runs["downrange_lift_down_km"]
    bound = np.where(up < 723.32, up - 723.32, np.where(down > 723.32, down - 723.32, 0.0))
    np.testing.assert_array_equal(runs["downrange_bound_km"], bound)
    assert (runs["downrange_bound_km"] != 0).any()  # some draw is short even lift up (run 34: tests/test_golden.py)
    assert (runs["downrange_km"] < runs["downrange_lift_up_km"]).all()  # no flown law goes farther than lift up
    np.testing.assert_allclose(runs["downrange_excess_km"],
                               runs["downrange_error_km"].abs() - runs["downrange_bound_km"].abs(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs["altitude_residual_km"], runs["altitude_error_km"] - runs["altitude_floor_km"],
                               rtol=0, atol=1e-12)
    by_law = {law: runs[runs["law"] == law].set_index("run") for law in ("nussbaum", "hgogl")}
    pd.testing.assert_frame_equal(by_law["nussbaum"][["downrange_bound_km", "altitude_floor_km"]],
                                  by_law["hgogl"][["downrange_bound_km", "altitude_floor_km"]])
    summary = pd.read_csv(folder / "summary.csv")
    assert set(summary["quantity"]) == {"downrange_error_km", "altitude_error_km", "abs_downrange_error_km",
                                        "abs_altitude_error_km", "downrange_excess_km", "altitude_residual_km",
                                        "downrange_bound_km", "altitude_floor_km", "crossrange_km",
                                        "abs_crossrange_km", "reversals", "downrange_beyond_loop_reach_km",
                                        "downrange_loop_reach_km", "along_track_miss_km", "abs_along_track_miss_km",
                                        "miss_distance_km", "peak_decel_g", "peak_dynamic_pressure_kpa",
                                        "peak_heat_rate_wcm2", "heat_load_jcm2", "t_peak_decel_s",
                                        "t_peak_dynamic_pressure_s", "h_peak_dynamic_pressure_km",
                                        "t_peak_heat_rate_s", "h_peak_heat_rate_km", "mach_final",
                                        "dynamic_pressure_final_pa", "h_final_km", "v_final_kms", "t_final_s"}
    for _, row in summary.iterrows():
        ok = runs[(runs["law"] == row["law"]) & (runs["status"] == "ok")]
        q = row["quantity"]
        values = ok[q[4:]].abs() if q.startswith("abs_") else ok[q]
        for key, value in statistics(values).items():
            assert row[key] == pytest.approx(value, rel=1e-12, abs=1e-12), (q, key)
        assert row["n_ok"] == len(ok)
        draws = runs[runs["law"] == row["law"]]
        assert row["unreachable_share"] == pytest.approx((draws["downrange_bound_km"] != 0).mean(), abs=1e-15)
    manifest = (folder / "manifest.json").read_text()
    for key in ("entryguide_version", "root_seed", "workers", "wall_time_s", "runs_per_s", "config"):
        assert f'"{key}"' in manifest
    md = (folder / "summary.md").read_text()
    assert "| Minimum |" in md and "## What bounds the miss" in md
    excess = statistics(runs[(runs["law"] == "nussbaum") & (runs["status"] == "ok")]["downrange_excess_km"])
    assert f"| nussbaum | {excess['median']:.4f} |" in md


def test_existing_campaign_folder_is_refused_without_resume(baseline):
    with pytest.raises(CampaignError, match="resume"):
        run_campaign(plan_with(small_config()), baseline.folder, workers=1, progress=False)


def test_non_nominal_statuses_are_recorded_not_raised(tmp_path):
    cfg = config_from_dict({
        "montecarlo": {"runs": 30, "chunk_size": 10, "laws": ["hgogl"]},
        "dispersions": {"density": {"distribution": "uniform", "low_pct": -70.0, "high_pct": 200.0}},
    })
    res = _run(tmp_path, "x", cfg, workers=2)
    counts = res.runs["status"].value_counts()
    assert counts.sum() == 30 and counts.get("ground_impact", 0) > 0 and counts.get("ok", 0) > 0
    row = res.summary.iloc[0]
    assert row["n_ground_impact"] == counts["ground_impact"]


def test_killed_worker_is_replaced_and_no_run_is_lost(tmp_path, kill_worker_at, baseline):
    killed = kill_worker_at(25)
    res = _run(tmp_path, "k", small_config(), workers=2)
    assert killed.exists()
    pd.testing.assert_frame_equal(baseline.runs, res.runs)


def test_corrupted_part_is_detected_and_reflown_on_resume(tmp_path, baseline):
    res = _run(tmp_path, "c", small_config(), workers=1)
    part = part_path(res.folder, "hgogl", 10, 20)
    data = part.read_bytes()
    part.write_bytes(data[: len(data) // 2])  # a truncated part, as a kill mid-write without rename would
    again = run_campaign(plan_with(small_config()), res.folder, workers=2, resume=True, progress=False)
    assert again.manifest["runs_flown_this_invocation"] == 10
    pd.testing.assert_frame_equal(baseline.runs, again.runs)


def _cli(*args, env=None):
    return [sys.executable, "-m", "entryguide", *args]


@pytest.mark.slow
@pytest.mark.parametrize("kill_after_parts", [1, 7, 19])
def test_sigkill_of_whole_campaign_then_resume_equals_uninterrupted(tmp_path, kill_after_parts, uninterrupted):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[montecarlo]\nruns = 200\nchunk_size = 10\n")
    out = tmp_path / "killed"
    proc = subprocess.Popen(_cli("montecarlo", "--config", str(cfg), "--out", str(out), "--workers", "2",
                                 "--no-progress"), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        if len(list((out / "parts").rglob("*.parquet"))) >= kill_after_parts if (out / "parts").exists() else False:
            break
        time.sleep(0.002)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "manifest.json").exists(), "campaign finished before the kill"
    done = subprocess.run(_cli("montecarlo", "--resume", "--out", str(out), "--no-progress"), capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    ref = uninterrupted(200, 10).folder  # flown once per session (conftest), shared by the three kill points
    a = read_parquet(out / "runs.parquet")
    b = read_parquet(ref / "runs.parquet")
    assert len(a) == 400 and not a.duplicated(["law", "run"]).any()
    pd.testing.assert_frame_equal(a, b)
    assert (out / "summary.csv").read_text() == (ref / "summary.csv").read_text()


def test_saved_trajectories_are_a_partitioned_dataset(tmp_path):
    import pyarrow.dataset as ds

    res = run_campaign(plan_with(small_config(runs=12, chunk=5), save_trajectories=True), tmp_path / "t", workers=2,
                       progress=False)
    dataset = ds.dataset(tmp_path / "t" / "trajectories", format="parquet", partitioning="hive")
    one = dataset.to_table(filter=(ds.field("law") == "hgogl") & (ds.field("run") == 7)).to_pandas()
    assert len(one) > 100
    assert one["t_s"].is_monotonic_increasing
    spacing = np.diff(one["t_s"].to_numpy()[:20])
    assert np.allclose(spacing, 1.0)  # montecarlo.trajectory_step_s
    row = res.runs[(res.runs["law"] == "hgogl") & (res.runs["run"] == 7)].iloc[0]
    assert one["downrange_km"].iloc[-1] == pytest.approx(row["downrange_km"], abs=1e-9)  # ends at the located V_f
    assert set(dataset.to_table(columns=["law"]).column("law").to_pylist()) == {"nussbaum", "hgogl"}


def test_a_bounds_part_holds_several_chunks_and_each_run_gets_its_own_draws_bounds(tmp_path):
    """Bounds parts span BOUND_CHUNKS chunks (8 here: 24 runs of chunks of 3), cut where the chunks are; every
    run of runs.parquet carries the bounds of its own draw, flown again here on that draw alone."""
    from entryguide.campaign.plan import BOUND_CHUNKS, campaign_inputs
    from entryguide.flight.bounds import fly_bounds

    config = small_config(runs=30, chunk=3, laws=["hgogl"])
    plan = plan_with(config)
    assert BOUND_CHUNKS == 8 and plan.bound_chunks == [(0, 24), (24, 30)]
    assert plan.bound_chunk_of(21, 24) == (0, 24) and plan.bound_chunk_of(24, 27) == (24, 30)
    result = run_campaign(plan, tmp_path / "c", workers=2, progress=False)
    assert sorted(p.name for p in (tmp_path / "c" / "bounds").glob("*.parquet")) == [
        "runs-0000000-0000024.parquet", "runs-0000024-0000030.parquet"]
    runs = result.runs.set_index("run").sort_index()
    setup, reference, _, inputs = campaign_inputs(config)
    for run in (0, 20, 23, 24, 29):  # either side of the parts' seam, the first and the last run
        alone = fly_bounds(setup, reference, inputs[run:run + 1])
        assert runs.loc[run, "downrange_lift_up_km"] == alone["downrange_lift_up_km"][0]
        assert runs.loc[run, "altitude_floor_km"] == alone["altitude_floor_km"][0]


def test_a_campaign_without_bounds_flies_none_and_the_same_law_runs(tmp_path):
    """[montecarlo] bounds = false: no bound flights, no bound columns, the laws' runs unchanged; the report says so."""
    import entryguide
    from entryguide.flight.bounds import has_bounds

    text = '[montecarlo]\nruns = 12\nchunk_size = 6\nlaws = ["nussbaum"]\n'
    (tmp_path / "with.toml").write_text(text)
    (tmp_path / "without.toml").write_text(text + "bounds = false\n")
    with_bounds = run_campaign(plan_with(load_config(tmp_path / "with.toml")), tmp_path / "a", workers=1,
                               progress=False)
    without = run_campaign(plan_with(load_config(tmp_path / "without.toml")), tmp_path / "b", workers=1,
                           progress=False)
    assert (tmp_path / "a" / "bounds").is_dir() and not (tmp_path / "b" / "bounds").exists()
    assert has_bounds(with_bounds.runs) and not has_bounds(without.runs)
    assert not any("bound" in c or "excess" in c or "residual" in c for c in without.runs.columns)
    pd.testing.assert_frame_equal(with_bounds.runs[list(without.runs.columns)], without.runs)
    assert "downrange_excess_km" in set(with_bounds.summary["quantity"])
    assert "downrange_excess_km" not in set(without.summary["quantity"])
    entryguide.build_report(tmp_path / "b", fly_nominal=True)
    assert "flown without the per-draw bounds (`[montecarlo] bounds = false`)" in (tmp_path / "b" / "report.md").read_text()
