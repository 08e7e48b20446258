"""Golden values: terminal results and draws pinned at full precision.

Any change of the physics, the laws, the reference design, the integrator or the seeding moves
at least one of these numbers (the closed loop turns a change in the last digits into a change far
above the tolerances: 1e-9 km is one micrometre). They were pinned from the code of commit
4c9c814 (before issue 9 changed any default); a deliberate change of results must re-pin them
and say why in its commit message.

Cases: the nominal vehicle (single-flight observer epsilon 1.78 s) and, with the campaign
observer epsilon 0.425 s, two Table 2 corners and the first three draws of the default campaign
(seed 20190425), each flown by both laws; open-loop flights at constant bank 0 and 180 deg; the
flight-like loop and the realistic dispersions; the `single` command's JSON; the default 40-run
campaign's summary; the ablation rows of the 24-run compare-laws report.  This is the only module
that pins results: the other tests check against definitions and independent computations (some
read the values here, e.g. tests/test_api.py).
"""
import math

import pytest

from entryguide.campaign.plan import plan_with
from entryguide.config.model import Config, Factors, MonteCarlo, Setup
from entryguide.flight.dispersions import sample_draws as sample_factors
from entryguide.flight.simulate import campaign_setup, fly_entry

KM = 1e-9  # km: one micrometre
S = 1e-9  # s

RUN0 = Factors(0.989233525813441, 0.9782821899955426, 1.0549152886892672, 0.9317642925093019)
RUN1 = Factors(0.9645440749670573, 0.8799810094420742, 1.2845047558419025, 0.8894516929341535)
RUN2 = Factors(0.990873080143338, 0.97693551400772, 0.7310133889503063, 0.771079498415291)
CASES = {
    "nominal": (False, Factors()),
    "corner_low_lift_high_drag": (True, Factors(1.05, 0.8, 0.7, 1.3)),
    "corner_high_lift_low_drag": (True, Factors(0.95, 1.2, 1.3, 0.7)),
    "run0": (True, RUN0),
    "run1": (True, RUN1),
    "run2": (True, RUN2),
}
# (case, law): t_final_s, downrange_km, h_final_km, saturation_time_s, max_abs_drag_error_ms2, max_abs_nussbaum_x
TERMINAL = {
    ("nominal", "nussbaum"): (226.08217916862384, 723.3109791950342, 10.000038654234686, 0.0,
                              0.002528427627495944, 0.0046667829807962675),
    ("nominal", "hgogl"): (226.08777152672448, 723.3199994986825, 9.999999987715, 0.0, 1.3570482337854628e-06, 0.0),
    ("corner_low_lift_high_drag", "nussbaum"): (207.3574176307381, 701.5326181629991, 8.973316164790504,
                                                171.27133890331373, 2.351148651183479, 0.021145137144065723),
    ("corner_low_lift_high_drag", "hgogl"): (207.44111225593687, 701.6650157271346, 8.951700164146587,
                                             165.48411006663497, 2.3119136826087328, 0.0),
    ("corner_high_lift_low_drag", "nussbaum"): (227.91500180299758, 726.9050404180616, 8.847401819089555,
                                                29.502220405963826, 1.5478548184708139, 0.004893542844291567),
    ("corner_high_lift_low_drag", "hgogl"): (230.0554028518047, 729.1333395844941, 8.998261738899146,
                                             30.659861345462794, 1.5381244340942537, 0.0),
    ("run0", "nussbaum"): (226.56290794194297, 724.3521852884178, 9.239199650774026, 34.399851589992934,
                           1.257582764101059, 0.0076939838984164035),
    ("run0", "hgogl"): (227.2970759396605, 725.2152340671512, 9.28202778828063, 35.423170529133905,
                        1.0542615232562866, 0.0),
    ("run1", "nussbaum"): (230.1054364158532, 731.4159147905116, 8.033030646324278, 38.26884998507433,
                           4.066611491731486, 0.006577377252615079),
    ("run1", "hgogl"): (235.1473448360767, 736.6883903258033, 8.364437452029051, 39.158887692941136,
                        4.052967481238504, 0.0),
    ("run2", "nussbaum"): (226.243571642532, 726.2867558868766, 7.460048086842562, 55.46254098663777,
                           9.38083664190016, 0.012106752005143221),
    ("run2", "hgogl"): (228.2591832716591, 729.0342413722108, 7.51946573447367, 56.26624421380031,
                        8.594441393724196, 0.0),
}
# (case, law): crossrange_km, gamma_final_deg, t_activation_s (pinned from the same code version)
TERMINAL_MORE = {
    ("nominal", "nussbaum"): (42.14265291109724, -16.532868541066513, 33.12887602874267),
    ("nominal", "hgogl"): (42.14338431146335, -16.53350623879604, 33.12887602874267),
    ("corner_low_lift_high_drag", "nussbaum"): (0.0735630877760027, -15.57860086386664, 33.192195153699764),
    ("corner_low_lift_high_drag", "hgogl"): (0.08636936069599542, -16.27191347806201, 33.192195153699764),
    ("corner_high_lift_low_drag", "nussbaum"): (82.36597554592672, -16.709390848785095, 33.96458329047951),
    ("corner_high_lift_low_drag", "hgogl"): (83.74698454062775, -16.589652373027683, 33.96458329047951),
    ("run0", "nussbaum"): (43.192949275733206, -16.56906295852333, 33.682657336422366),
    ("run0", "hgogl"): (43.64952138700524, -16.54972125673088, 33.682657336422366),
    ("run1", "nussbaum"): (55.94771370998698, -16.927274087993364, 34.54739530186884),
    ("run1", "hgogl"): (57.75920059849361, -16.659006412331056, 34.54739530186884),
    ("run2", "nussbaum"): (19.11866714387774, -16.491814071053156, 34.991176277568634),
    ("run2", "hgogl"): (19.811008218635887, -16.560117112026347, 34.991176277568634),
}
# run 0 of the default campaign at constant bank (open loop, campaign set-up): status, t_final_s, downrange_km, h_final_km
CONSTANT_BANK = {
    0.0: ("ok", 414.43352060339413, 1040.6593803983762, 6.662868793988309),
    180.0: ("ground_impact", 103.16388852063234, 558.8241393519902, 0.0),
}
DRAWS = {
    "random": {"seed": [3511435321700449706, 2779333669372456383, 7169908079838320317],
               "mass_factor": [0.989233525813441, 0.9645440749670573, 0.990873080143338],
               "density_factor": [0.9782821899955426, 0.8799810094420742, 0.97693551400772],
               "cl_factor": [1.0549152886892672, 1.2845047558419025, 0.7310133889503063],
               "cd_factor": [0.9317642925093019, 0.8894516929341535, 0.771079498415291]},
    "lhs": {"mass_factor": [0.9939407747679675, 1.0401420756830808],
            "density_factor": [0.9645742835223005, 0.845442511785724],
            "cl_factor": [0.7493499245666644, 0.8598303934738369],
            "cd_factor": [0.788916790667882, 1.1831382664036498]},
    "sobol": {"mass_factor": [1.0426431545056403, 0.996570466272533],
              "density_factor": [1.016881813853979, 0.8008453197777271],
              "cl_factor": [0.9846119400113821, 1.2834701515734195],
              "cd_factor": [0.87116061411798, 1.1391192603856326]},
}


def golden_setup(campaign: bool) -> Setup:
    return campaign_setup(Setup(), 0.425) if campaign else Setup()


def test_reference_design_is_pinned(reference):
    assert reference.bank_high_deg == pytest.approx(56.043560440210896, abs=1e-9)
    assert reference.bank_low_deg == pytest.approx(47.348373657172225, abs=1e-9)
    assert reference.t_final_s == pytest.approx(226.08777192133132, abs=S)
    assert reference.table.shape == (2860, 4)


@pytest.mark.parametrize("case,law", sorted(TERMINAL))
def test_terminal_values_are_pinned(case, law, reference):
    campaign, factors = CASES[case]
    t = fly_entry(golden_setup(campaign), law, factors, reference=reference).terminal
    t_final, downrange, h_final, sat, max_err, max_x = TERMINAL[(case, law)]
    assert t["status"] == "ok"
    assert t["downrange_km"] == pytest.approx(downrange, abs=KM)
    assert t["h_final_km"] == pytest.approx(h_final, abs=KM)
    assert t["t_final_s"] == pytest.approx(t_final, abs=S)
    assert t["saturation_time_s"] == pytest.approx(sat, abs=S)
    assert t["max_abs_drag_error_ms2"] == pytest.approx(max_err, rel=1e-9, abs=1e-15)
    if law == "nussbaum":  # the law that reports X
        assert t["max_abs_nussbaum_x"] == pytest.approx(max_x, rel=1e-9, abs=1e-15)
    crossrange, gamma_final, t_act = TERMINAL_MORE[(case, law)]
    assert t["crossrange_km"] == pytest.approx(crossrange, abs=KM)
    assert t["gamma_final_deg"] == pytest.approx(gamma_final, abs=1e-9)
    assert t["t_activation_s"] == pytest.approx(t_act, abs=S)


def test_reference_bank_flown_open_loop_is_pinned(reference):
    t = fly_entry(Setup(), "open-loop", reference=reference).terminal
    assert t["status"] == "ok"
    assert t["downrange_km"] == pytest.approx(723.3199999937381, abs=KM)
    assert t["h_final_km"] == pytest.approx(9.999999999947704, abs=KM)


@pytest.mark.parametrize("bank", sorted(CONSTANT_BANK))
def test_constant_bank_flights_are_pinned(bank):
    status, t_final, downrange, h_final = CONSTANT_BANK[bank]
    t = fly_entry(golden_setup(True), "open-loop", RUN0, bank_deg=bank).terminal
    assert t["status"] == status
    assert t["t_final_s"] == pytest.approx(t_final, abs=S)
    assert t["downrange_km"] == pytest.approx(downrange, abs=KM)
    assert t["h_final_km"] == pytest.approx(h_final, abs=KM)


@pytest.mark.parametrize("sampling", sorted(DRAWS))
def test_first_draws_of_the_seeded_campaign_are_pinned(sampling):
    config = Config(montecarlo=MonteCarlo(runs=8, sampling=sampling))
    draws = sample_factors(config)
    pinned = DRAWS[sampling]
    n = len(pinned["mass_factor"])
    for column, values in pinned.items():
        got = draws[column].iloc[:n].tolist()
        if column == "seed":
            assert got == values
        else:
            assert got == pytest.approx(values, rel=1e-15, abs=0.0), column
    if sampling == "random":  # the default campaign's draws are these, whatever its run count
        default = sample_factors(plan_with(Config(), runs=3).config)
        assert default["seed"].tolist() == pinned["seed"]
        assert all(math.isclose(a, b, rel_tol=1e-15) for a, b in zip(default["cd_factor"], pinned["cd_factor"]))


# the flight-like loop and the realistic dispersions, pinned at a1317fe: the guidance cycle, the actuator, the
# reversals, the sensors and navigation errors and the Gauss-Markov density all move these numbers
# (case, law): t_final_s, downrange_km, h_final_km, crossrange_km, reversals
REALISM = {
    ("flight_run1", "nussbaum"): (201.91232103380645, 691.9002363752995, 8.022980216031556, -1.0378499647425716, 2),
    ("flight_run1", "hgogl"): (199.78987087570488, 691.635670024, 6.898362263979834, -1.1176517492607496, 2),
    ("realistic_draw1", "nussbaum"): (209.48065678341268, 697.1507521943676, 9.017098133631862, 0.4881531449130471,
                                      2),
    ("realistic_draw1", "hgogl"): (200.62448756977298, 693.0201368337781, 8.513841903639332, 0.4147032405388894, 4),
}


@pytest.fixture(scope="module")
def realism_cases():
    """configs/flight.toml with Table 2's run 1; configs/mars-realistic-fixed-vf.toml's draw 1 (seed 20190425)."""
    import dataclasses
    from pathlib import Path

    from entryguide.config.parse import load_config
    from entryguide.flight.dispersions import DispersionModel, sample_draws
    from entryguide.flight.reference import build_reference

    configs = Path(__file__).resolve().parents[1] / "configs"
    flight = campaign_setup(load_config(configs / "flight.toml").setup, 0.425)
    cfg = load_config(configs / "mars-realistic-fixed-vf.toml")
    cfg = dataclasses.replace(cfg, montecarlo=dataclasses.replace(cfg.montecarlo, runs=3))
    realistic = campaign_setup(cfg.setup, cfg.montecarlo.observer_gain_eps)
    return {"flight_run1": dict(setup=flight, factors=RUN1, reference=build_reference(flight)),
            "realistic_draw1": dict(setup=realistic, draws=sample_draws(cfg).iloc[[1]],
                                    model=DispersionModel.of(cfg), reference=build_reference(realistic))}


@pytest.mark.parametrize("case,law", sorted(REALISM))
def test_flight_like_and_realistic_terminal_values_are_pinned(case, law, realism_cases):
    kw = dict(realism_cases[case])
    t = fly_entry(kw.pop("setup"), law, kw.pop("factors", Factors()), **kw).terminal
    t_final, downrange, h_final, crossrange, reversals = REALISM[(case, law)]
    assert t["status"] == "ok"
    assert t["t_final_s"] == pytest.approx(t_final, abs=S)
    assert t["downrange_km"] == pytest.approx(downrange, abs=KM)
    assert t["h_final_km"] == pytest.approx(h_final, abs=KM)
    assert t["crossrange_km"] == pytest.approx(crossrange, abs=KM)
    assert t["reversals"] == reversals


# ---------------------------------------------------------------------------------------------------------------
# golden values formerly pinned beside the tests that produce them (tests/test_cli.py, test_campaign.py,
# test_report.py), moved here unchanged so that a deliberate change of results re-pins this one module

# `entryguide single --law hgogl --json --density-factor 0.9` (single-case observer epsilon; pinned at 4c9c814's
# code version): downrange_km, h_final_km, t_final_s
SINGLE_CLI_HGOGL_DENSITY_09 = (724.5748613698893, 9.038026897240343, 226.6866734279544)


def test_single_cli_json_is_pinned():
    import json

    from typer.testing import CliRunner

    from entryguide.cli import app

    r = CliRunner().invoke(app, ["single", "--law", "hgogl", "--json", "--density-factor", "0.9"])
    assert r.exit_code == 0, r.output
    obj = json.loads(r.output)
    downrange, h_final, t_final = SINGLE_CLI_HGOGL_DENSITY_09
    assert obj["status"] == "ok"
    assert obj["downrange_km"] == pytest.approx(downrange, abs=KM)
    assert obj["downrange_error_km"] == pytest.approx(downrange - 723.32, abs=KM)
    assert obj["altitude_error_km"] == pytest.approx(h_final - 10.0, abs=KM)
    assert obj["t_final_s"] == pytest.approx(t_final, abs=S)


# the 40-run default campaign (seed 20190425, tests/conftest.py default_campaign): law -> quantity -> (mean, std).
# downrange_excess_km re-pinned when the bound flights moved to the step-controlled Dormand-Prince pair
# (core/extremes.py): by 1.0e-8 km (10 micrometres) in the mean; every law's own value unchanged.
SUMMARY_GOLDEN = {
    "nussbaum": {"downrange_error_km": (0.939208298968498, 15.186856594844011),
                 "altitude_error_km": (-0.9054344805292089, 1.943606121141471),
                 "downrange_excess_km": (10.851646762467123, 10.312961670608109),
                 "altitude_residual_km": (-0.03222347583619311, 0.07933923970934363)},
    "hgogl": {"downrange_error_km": (2.739762989665098, 23.671406751638376),
              "altitude_error_km": (-0.945216254493846, 1.3503765059599184),
              "downrange_excess_km": (17.00054752566096, 16.321201132916897),
              "altitude_residual_km": (-0.07200524980083017, 0.6507596698061617)},
}
SUMMARY_UNREACHABLE_RUNS = [34]  # 6.9 km short even lift up: unreachable share 1/40
SUMMARY_MD_EXCESS_ROW = "| nussbaum | 8.7798 |"  # summary.md, "What bounds the miss": median excess of nussbaum


def test_default_campaign_summary_is_pinned(default_campaign):
    import pandas as pd

    folder = default_campaign.folder
    runs = pd.read_parquet(folder / "runs.parquet")
    for law in ("nussbaum", "hgogl"):
        rows = runs[runs["law"] == law]
        assert sorted(rows.loc[rows["downrange_bound_km"] != 0, "run"]) == SUMMARY_UNREACHABLE_RUNS, law
    summary = pd.read_csv(folder / "summary.csv")
    for _, row in summary.iterrows():
        assert row["unreachable_share"] == pytest.approx(1 / 40, abs=1e-15)
        if row["quantity"] in SUMMARY_GOLDEN[row["law"]]:
            mean, std = SUMMARY_GOLDEN[row["law"]][row["quantity"]]
            assert row["mean"] == pytest.approx(mean, abs=1e-9), (row["law"], row["quantity"])
            assert row["std"] == pytest.approx(std, abs=1e-9), (row["law"], row["quantity"])
    assert SUMMARY_MD_EXCESS_ROW in (folder / "summary.md").read_text()


# the ablation rows of the 24-run compare-laws report (tests/conftest.py compare_folder, seed 20190425; flown at
# 8d58a64) that the campaign's own statistics do not cross-check: downrange mean and std, altitude std (km),
# nominal downrange error (m)
ABLATION_GOLDEN = {
    "without the integral term (alpha3 = 0)": ("5.53", "24.67", "1.338", "-13.9"),
    "damping-gain cap 1.0 1/s": ("2.21", "16.30", "1.928", "-392.9"),
    "damping-gain cap 3.0 1/s": ("3.27", "15.82", "1.941", "353.2"),
    "no damping term (cap 1e-9 1/s), k = 2.7 1/s": ("2.98", "15.83", "1.940", "-9.0"),
    "dg*/dt by the chain rule (gstar_rate = analytic)": ("3.22", "16.02", "1.942", "-9.0"),
}


def test_report_ablation_variants_keep_their_golden_values(compare_folder):
    """A change to a variant's configuration, or to the part of the law it exercises, moves its row."""
    from helpers import table_rows as _table_rows

    rows = _table_rows((compare_folder / "report.md").read_text(), "Ablation: which part of the paper's law does what")
    for name, (mean, std, alt_std, nominal) in ABLATION_GOLDEN.items():
        row = rows[name]
        assert row["runs ok"] == "24/24", name
        got = (row["downrange mean (km)"], row["downrange std (km)"], row["altitude std (km)"],
               row["nominal downrange error (m)"])
        assert got == (mean, std, alt_std, nominal), name
