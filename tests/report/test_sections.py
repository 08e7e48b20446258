"""report/sections.py on small hand-made summaries and runs: Table 3 with a study's printed rows, the tails, the
lateral, loads and deploy sections, the bounds' and the misses' numbers, the set-up's texts and dispersion rows.

Oracles: the hand-made summary's own numbers formatted as stated (4 decimals unless a column says otherwise), the
statistics of hand-made runs written again (tests/oracles.py), and the expected texts written out.
"""
import math

import numpy as np
import pandas as pd
import pytest
from oracles import correlation, percentile, statistics

from entryguide.config.model import Actuator, Guidance, Lateral, Setup
from entryguide.config.parse import config_from_dict
from entryguide.report.sections import (
    bounds_facts,
    deploy_blocks,
    dispersion_rows,
    lateral_blocks,
    law_parameters_text,
    loads_blocks,
    loop_text,
    miss_facts,
    table3_blocks,
)

STATS = ("min", "max", "mean", "std", "median", "p01", "p90", "p99")
TAILS = ("p01", "p99", "p00135", "p99865")


def _summary_row(law, quantity, base, **more):
    """Statistics base + 0.001 * i (i the statistic's index), tails with their intervals, and ``more``."""
    row = {"law": law, "quantity": quantity}
    row.update({k: base + 0.001 * i for i, k in enumerate(STATS)})
    for k in TAILS:
        row.setdefault(k, base + 0.5)
        row[f"{k}_ci_low"], row[f"{k}_ci_high"] = base, base + 1.0
    row["p99865_ci_high"] = math.inf  # 3-sigma high: not pinned by few runs
    row["n_ok"] = 1000
    row.update(more)
    return row


def _summary(laws=("nussbaum", "hgogl")):
    rows = []
    for j, law in enumerate(laws):
        for k, q in enumerate(("downrange_error_km", "altitude_error_km")):
            rows.append(_summary_row(law, q, 10.0 * j + k))
            rows.append(_summary_row(law, "abs_" + q, 10.0 * j + k + 0.25))
    return pd.DataFrame(rows)


def test_table3_has_signed_and_absolute_rows_per_law_and_the_printed_rows_of_a_study():
    published = [("paper", {("hgogl", "downrange_error_km"): {"min": -0.0191, "mean": 2.4492}}, "Read them so.")]
    blocks = table3_blocks(_summary(), ["nussbaum", "hgogl"], published)
    assert blocks[0].text == "Monte Carlo statistics (Table 3 layout)"
    assert blocks[1].text.endswith("the published statistics of *paper*. Read them so.")
    downrange = blocks[3].rows
    assert blocks[2].text == "**Downrange error (km)**"
    assert downrange[0] == ["Law", "error", "Minimum", "Maximum", "Average", "Standard deviation", "Median",
                            "1st percentile", "90th percentile", "99th percentile"]
    assert downrange[1] == ["nussbaum", "signed", "0.0000", "0.0010", "0.0020", "0.0030", "0.0040", "0.0050", "0.0060",
                            "0.0070"]
    assert downrange[2][:3] == ["nussbaum", "absolute", "0.2500"]
    assert downrange[3][:3] == ["hgogl", "signed", "10.0000"] and downrange[4][:3] == ["hgogl", "absolute", "10.2500"]
    assert downrange[5] == ["hgogl (paper)", "as printed", "-0.0191", "-", "2.4492", "-", "-", "-", "-", "-"]
    altitude = blocks[5].rows
    assert len(altitude) == 5 and altitude[3][2] == "11.0000"  # no printed altitude rows given
    tails = blocks[-1].rows
    assert tails[1][:2] == ["nussbaum", "Absolute downrange error (km)"]
    assert tails[1][2] == "0.2550 [0.2500, 1.2500]" and tails[1][3] == "0.2570 [0.2500, 1.2500]"  # p01, p99
    assert tails[1][5] == "needs at least 2731 runs"  # the 99.865th: its interval is open above


def test_without_a_study_table3_says_nothing_of_published_statistics():
    blocks = table3_blocks(_summary(["eso"]), ["eso"])
    assert "published" not in blocks[1].text and len(blocks[3].rows) == 3


def _with(summary, *rows):
    return pd.concat([summary, pd.DataFrame(list(rows))], ignore_index=True)


def test_lateral_section_reads_the_crossrange_and_reversal_statistics():
    assert lateral_blocks(_summary(), ["nussbaum"], Setup()) == []  # no crossrange quantities: no section
    s = _with(_summary(["nussbaum"]), _summary_row("nussbaum", "crossrange_km", 1.0),
              _summary_row("nussbaum", "abs_crossrange_km", 2.0), _summary_row("nussbaum", "reversals", 3.0, max=7.0))
    off = lateral_blocks(s, ["nussbaum"], Setup())
    assert "Bank reversals are off" in off[1].text
    assert off[2].rows[1] == ["nussbaum", "1.002", "1.003", "2.004", "2.007", "2.001", "3", "7"]
    on = lateral_blocks(s, ["nussbaum"], Setup(lateral=Lateral(True)))
    assert "corridor (L/D)/600 (v/v_sat)^2 + 1 km / r0, |bank| kept in [15, 165] deg" in on[1].text


def test_loads_section_has_the_tails_of_each_load_with_the_3_sigma_interval():
    assert loads_blocks(_summary(), ["hgogl"], Setup()) == []
    loads = [_summary_row("hgogl", q, b) for q, b in (("peak_decel_g", 9.0), ("peak_dynamic_pressure_kpa", 11.0),
                                                      ("peak_heat_rate_wcm2", 27.0), ("heat_load_jcm2", 2300.0))]
    blocks = loads_blocks(_with(_summary(["hgogl"]), *loads), ["hgogl"], Setup())
    assert "k = 0.00019027 kg^0.5/m and nose radius 1.125 m" in blocks[1].text
    rows = blocks[2].rows
    assert rows[1] == ["hgogl", "Peak deceleration (Earth g)", "9.004", "9.007", "needs at least 2731 runs",
                       "9.001"]
    assert [r[1] for r in rows[1:]] == ["Peak deceleration (Earth g)", "Peak dynamic pressure (kPa)",
                                        "Peak heat rate (W/cm^2)", "Heat load (J/cm^2)"]


def test_deploy_section_gives_the_share_inside_the_box_and_the_final_mach_and_pressure(tmp_path):
    rows = [_summary_row("nussbaum", "mach_final", 2.0, in_deploy_box_share=0.975),
            _summary_row("nussbaum", "dynamic_pressure_final_pa", 600.0, in_deploy_box_share=0.975),
            _summary_row("nussbaum", "h_final_km", 10.0, in_deploy_box_share=0.975)]
    figs = [("fig11_deploy_box.png", "the box"), ("fig9_bounds.png", "bounds")]
    blocks = deploy_blocks(_with(_summary(["nussbaum"]), *rows), None, ["nussbaum"], Setup(), figs)
    assert "Mach 1.1 to 2.2, dynamic pressure 250 to 850 Pa, altitude at least 5 km" in blocks[1].text
    assert blocks[2].rows[1] == ["nussbaum", "97.5 %", "2.005", "2.004", "2.007", "600.0", "600.0", "600.0",
                                 "10.01", "10.00"]  # 1st percentile, median: the altitude's low side
    assert [b.path for b in blocks if b.kind == "figure"] == ["fig11_deploy_box.png"]
    assert deploy_blocks(_summary(), None, ["nussbaum"], Setup(), figs) == []


def _runs():
    """Two laws on five draws; nussbaum's run 4 fails; the floors and bounds per draw, shared by the laws."""
    floor = [-0.5, 0.3, 1.2, -1.0, 0.1]
    bound = [0.0, -6.9, 0.0, 0.0, 2.5]
    rows = []
    for law, dr, alt in (("nussbaum", [1.0, -8.0, 3.0, -2.0, 40.0], [-0.4, 0.5, 1.0, -1.1, 9.0]),
                         ("hgogl", [2.0, -9.5, -4.0, 1.5, 3.0], [-0.7, 0.1, 1.5, -0.8, 0.3])):
        for run in range(5):
            status = "ground_impact" if (law, run) == ("nussbaum", 4) else "ok"
            rows.append({"law": law, "run": run, "status": status, "downrange_error_km": dr[run],
                         "altitude_error_km": alt[run], "altitude_floor_km": floor[run],
                         "downrange_bound_km": bound[run], "lift_up_status": "ok" if run != 1 else "time_limit",
                         "altitude_residual_km": alt[run] - floor[run],
                         "downrange_excess_km": abs(dr[run]) - abs(bound[run]), "saturation_time_s": 10.0 + run})
    return pd.DataFrame(rows)


def test_bounds_facts_are_the_statistics_of_the_draws_and_of_each_laws_ok_runs():
    runs = _runs()
    fx = bounds_facts(runs, ["nussbaum", "hgogl"])
    floor = [-0.5, 0.3, 1.2, -1.0, 0.1]
    assert fx["n_draws"] == 5 and fx["floor_std_km"] == pytest.approx(statistics(floor)["std"], rel=1e-14)
    assert (fx["floor_min_km"], fx["floor_max_km"]) == (-1.0, 1.2)
    assert (fx["n_unreachable"], fx["unreachable_share"]) == (2, 0.4)
    assert (fx["worst_shortfall_km"], fx["worst_overshoot_km"], fx["lift_up_not_ok"]) == (-6.9, 2.5, 1)
    n = fx["laws"]["nussbaum"]
    ok_alt, ok_floor = [-0.4, 0.5, 1.0, -1.1], floor[:4]
    excess = sorted([1.0, 8.0 - 6.9, 3.0, 2.0])
    assert n["n_ok"] == 4
    assert n["altitude_std_km"] == pytest.approx(statistics(ok_alt)["std"], rel=1e-13)
    assert n["floor_correlation"] == pytest.approx(correlation(ok_alt, ok_floor), rel=1e-12)
    assert n["residual_mean_km"] == pytest.approx(np.mean(np.subtract(ok_alt, ok_floor)), rel=1e-13)
    assert n["excess_median_km"] == pytest.approx(percentile(excess, 50), rel=1e-13)
    assert n["excess_p90_km"] == pytest.approx(percentile(excess, 90), rel=1e-13)
    assert n["excess_p99_km"] == pytest.approx(percentile(excess, 99), rel=1e-13)
    assert n["saturation_mean_s"] == pytest.approx(11.5, rel=1e-15)
    assert fx["laws"]["hgogl"]["n_ok"] == 5


def test_bounds_facts_of_a_law_with_too_few_ok_runs_are_nan():
    runs = _runs()
    runs.loc[(runs["law"] == "hgogl") & (runs["run"] > 1), "status"] = "non_finite"
    h = bounds_facts(runs, ["nussbaum", "hgogl"])["laws"]["hgogl"]
    assert h["n_ok"] == 2 and math.isnan(h["floor_correlation"])  # a correlation needs three
    assert math.isfinite(h["altitude_std_km"]) and math.isfinite(h["excess_median_km"])


def test_miss_facts_are_the_downrange_statistics_of_the_ok_runs():
    rows = _runs()[lambda r: r["law"] == "nussbaum"]
    f = miss_facts(rows)
    dr = [1.0, -8.0, 3.0, -2.0]
    assert (f["runs"], f["ok"]) == (5, 4)
    assert f["abs_mean_km"] == pytest.approx(3.5, rel=1e-15)
    assert f["abs_p95_km"] == pytest.approx(percentile(sorted(map(abs, dr)), 95), rel=1e-14)
    assert f["mean_km"] == pytest.approx(-1.5, rel=1e-15) and f["std_km"] == pytest.approx(statistics(dr)["std"])
    assert f["altitude_std_km"] == pytest.approx(statistics([-0.4, 0.5, 1.0, -1.1])["std"], rel=1e-14)
    none = miss_facts(rows.assign(status="skip_out"))
    assert none["ok"] == 0 and all(math.isnan(none[k]) for k in ("abs_mean_km", "abs_p95_km", "mean_km", "std_km"))


def test_the_loop_text_names_each_feature_and_its_settings():
    assert loop_text(Setup()) == ("law continuous (the paper); actuator ideal (the paper); no reversals (the paper)")
    flight = Setup(guidance=Guidance(0.5), actuator=Actuator("second-order"), lateral=Lateral(True))
    assert loop_text(flight) == ("law sampled at 0.5 s, command held; actuator second order, kp 0.56 1/s^2, "
                                 "kd 1.3 1/s, 20 deg/s, 5 deg/s^2; reversals on (K 600, y_min 1 km, |bank| >= 15 deg)")


def test_a_laws_parameters_text_in_config_units():
    text = law_parameters_text(Setup(), "nussbaum")
    assert text.startswith("alpha1 1.982, alpha2 3, alpha3 0.1, eps0 6.5, tau 1, gamma_x 0.0005, k 1, gstar_max 1, ")
    assert "observer_input applied, gstar_rate filter" in text
    assert law_parameters_text(Setup(), "hgogl") == "k1_per_s2 0.0710059, k2_per_s 0.304923"  # derived, 6 digits
    assert law_parameters_text(Setup(), "state-feedback").endswith(" (an idealisation)")


def test_dispersion_rows_give_each_distribution_its_bounds_or_moments():
    config = config_from_dict({
        "dispersions": {"mass": {"distribution": "normal", "mean_pct": 0.5, "sigma_pct": 1.5},
                        "entry_speed": {"distribution": "truncnormal", "mean_ms": 0.0, "sigma_ms": 2.0, "low_ms": -5.0,
                                        "high_ms": 5.0}},
        "sensors": {"drag_bias": {"low_ms2": -0.01, "high_ms2": 0.01}, "drag_noise_ms2": 0.02},
        "atmosphere": {"perturbation": {"model": "gauss-markov", "sigma_pct": 8.0, "correlation_km": 12.0,
                                        "grid_km": 2.0}},
        "guidance": {"cycle_s": 1.0}})
    rows = dispersion_rows(config)
    assert rows[0] == ["Dispersion", "distribution", "bounds or moments"]
    assert rows[1] == ["mass deviation", "normal", "mean 0.5, sigma 1.5 %"]
    assert rows[2] == ["density deviation", "uniform", "[-20, 20] %"]  # Table 2's, kept
    assert ["entry speed", "truncnormal", "mean 0, sigma 2, truncated to [-5, 5] m/s"] in rows
    assert ["accelerometer bias on the sensed drag", "uniform", "[-0.01, 0.01] m/s^2"] in rows
    assert rows[-2] == ["density shape", "Gauss-Markov in altitude",
                        "sigma 8 %, correlation length 12 km, nodes every 2 km"]
    assert rows[-1] == ["accelerometer noise", "white, per guidance cycle", "sigma 0.02 (drag), 0 (lift) m/s^2"]
