"""report/terminal.py: the text and JSON of `single` for a hand-made flight, the match with a stored run, what a
configuration disperses that `single` does not fly, the laws table's wrapping, the --out checks.

Oracle: each printed figure written again from the hand-made terminal values with its stated format and unit.
"""
import dataclasses
import math
from types import SimpleNamespace

import pytest

from entryguide.config.model import Config, Factors, Setup
from entryguide.config.parse import config_from_dict
from entryguide.errors import OutputError
from entryguide.flight.simulate import Flight
from entryguide.report.terminal import (
    SINGLE_JSON_KEYS,
    check_out_file,
    check_out_folder,
    laws_table,
    matches,
    not_flown,
    single_json,
    single_report,
)

TERMINAL = {
    "status": "ok", "t_final_s": 226.0821, "h_final_km": 10.0386, "v_final_kms": 0.503, "downrange_km": 723.3109,
    "downrange_error_km": -0.0091, "altitude_error_km": 0.0386, "crossrange_km": 42.1427, "lon_deg": 12.1236,
    "lat_deg": -0.7107, "gamma_final_deg": -16.53, "saturation_time_s": 3.25, "max_abs_drag_error_ms2": 0.00253,
    "t_activation_s": 33.1289, "along_track_miss_km": -45.0, "miss_distance_km": 61.6, "peak_decel_g": 9.876,
    "t_peak_decel_s": 101.44, "peak_dynamic_pressure_kpa": 11.234, "t_peak_dynamic_pressure_s": 99.5,
    "h_peak_dynamic_pressure_km": 31.2, "peak_heat_rate_wcm2": 27.345, "t_peak_heat_rate_s": 80.25,
    "h_peak_heat_rate_km": 41.5, "heat_load_jcm2": 2345.6, "temperature_final_k": 212.5, "mach_final": 2.124, "dynamic_pressure_final_pa": 686.25, "in_deploy_box": True,
    "deploy_cause": "velocity", "reversals": 0, "reversal_times_s": [],
}


def _flight(**changes):
    return Flight("nussbaum", Factors(1.0, 0.95, 1.1, 0.9), dict(TERMINAL, **changes), None, Setup())


def test_single_report_prints_each_figure_with_its_unit():
    lines = single_report(_flight()).splitlines()
    assert lines[0] == "law nussbaum   factors: mass 1.0000  density 0.9500  CL 1.1000  CD 0.9000"
    assert lines[1] == "status               ok"
    assert lines[2] == "final time           226.082 s   (v = 503.0 m/s)"
    assert lines[3] == "downrange error      -0.0091 km   (flown 723.3109 km, target 723.32 km)"
    assert lines[4] == "altitude error       +0.0386 km   (final 10.0386 km, target 10 km)"
    assert lines[5] == "crossrange           +42.143 km   (lon 12.1236 deg, lat -0.7107 deg)"
    assert lines[6] == "from the target      -45.000 km along the track (+: past it), 61.600 km away"
    assert lines[7] == "time in saturation   3.25 s"
    assert lines[8] == "max |drag error|     0.0025 m/s^2   (feedback on at 33.13 s)"
    assert lines[9] == "peak deceleration    9.876 g   (at 101.4 s; Earth g)"
    assert lines[10] == "peak dyn. pressure   11.234 kPa   (at 99.5 s, 31.20 km)"
    assert lines[11] == ("peak heat rate       27.34 W/cm^2   (at 80.2 s, 41.50 km; heat load 2346 J/cm^2; stagnation "
                         "point, Sutton-Graves, nose radius 1.125 m)")
    assert lines[12] == ("at the end           Mach 2.124 (T 212.5 K), dynamic pressure 686.2 Pa: inside the deploy box "
                         "(Mach 1.1-2.2, 250-850 Pa, h >= 5 km)")
    assert lines[13] == "bank reversals       none"
    assert len(lines) == 14


def test_single_report_says_never_outside_the_reversals_and_what_it_wrote(tmp_path):
    text = single_report(_flight(t_activation_s=math.nan, in_deploy_box=False, reversals=3,
                                 reversal_times_s=[120.04, 150.55]), written=[tmp_path / "a", tmp_path / "b"],
                         skipped=["sensor errors"])
    assert "(feedback on never)" in text and ": outside the deploy box" in text
    assert "bank reversals       3, at 120.0, 150.6 s (times of the first 2)" in text
    assert "not flown            sensor errors: single flies the undispersed set-up" in text
    assert text.endswith(f"wrote {tmp_path / 'a'} and {tmp_path / 'b'}")
    two = single_report(_flight(reversals=2, reversal_times_s=[1.0, 2.0]))
    assert two.endswith("bank reversals       2, at 1.0, 2.0 s")


def test_a_re_flown_run_matches_only_when_every_figure_is_equal():
    stored = {k: TERMINAL[k] for k in SINGLE_JSON_KEYS}
    stored.update(run=17, flown_by="entryguide 0.0")
    assert matches(_flight(), stored)
    assert "re-flown run 17: matches the stored terminal values: yes, every field exactly" in single_report(_flight(), stored)
    assert not matches(_flight(downrange_km=723.3109 + 1e-12), stored)  # exact, not close
    assert matches(_flight(t_activation_s=math.nan), dict(stored, t_activation_s=math.nan))  # nan equals nan
    older = {k: v for k, v in stored.items() if k != "mach_final"}  # a column an older campaign lacks
    assert matches(_flight(mach_final=9.9), older)
    text = single_report(_flight(altitude_error_km=0.5), stored)
    stored_altitude = TERMINAL["altitude_error_km"]
    assert (f"matches the stored terminal values: NO: altitude_error_km stored {stored_altitude!r}, flown 0.5, "
            f"difference {0.5 - stored_altitude:+.3g}; campaign flown by entryguide 0.0, re-flown by") in text


def test_single_json_has_every_documented_key_and_nulls_for_non_finite_values():
    obj = single_json(_flight(t_activation_s=math.nan, reversals=1, reversal_times_s=[99.5]), skipped=["x"])
    assert set(SINGLE_JSON_KEYS) <= set(obj)
    assert obj["t_activation_s"] is None and obj["downrange_km"] == 723.3109
    assert obj["reversals"] == 1 and obj["reversal_times_s"] == [99.5] and obj["law"] == "nussbaum"
    assert (obj["mass_factor"], obj["density_factor"], obj["cl_factor"], obj["cd_factor"]) == (1.0, 0.95, 1.1, 0.9)
    assert obj["not_flown"] == ["x"] and "run" not in obj
    stored = dict({k: TERMINAL[k] for k in SINGLE_JSON_KEYS}, run=4)
    again = single_json(_flight(), stored)
    assert again["run"] == 4 and again["matches_stored_run"] is True


def test_not_flown_names_each_kind_of_dispersion_once():
    assert not_flown(Config()) == []
    config = config_from_dict({
        "dispersions": {"entry_speed": {"low_ms": -5.0, "high_ms": 5.0}, "entry_flight_path": {"low_deg": -0.1,
                                                                                               "high_deg": 0.1},
                        "scale_height": {"low_pct": -2.0, "high_pct": 2.0}},
        "sensors": {"drag_bias": {"low_ms2": -0.01, "high_ms2": 0.01}, "drag_noise_ms2": 0.02},
        "guidance": {"cycle_s": 1.0}})
    assert not_flown(config) == ["scale height dispersion", "entry-state dispersions", "sensor errors",
                                 "accelerometer noise"]
    assert not_flown(dataclasses.replace(Config(), atmosphere=dataclasses.replace(Config().atmosphere,
                                                                                  model="gauss-markov"))) == [
        "gauss-markov atmosphere perturbation"]


def _laws():
    return [SimpleNamespace(name="nussbaum", label="Nussbaum law (paper)", source="Yan, He & Wei, Eq. (19), (22)-(24)"),
            SimpleNamespace(name="pd-drag", label="PD drag tracking", source="a tiny example law " * 4)]


def test_laws_table_is_one_row_per_law_when_it_fits_else_the_source_under_the_label():
    wide = laws_table(_laws(), width=200).splitlines()
    assert wide[0].split() == ["name", "label", "source"]
    assert wide[1] == "nussbaum  Nussbaum law (paper)  Yan, He & Wei, Eq. (19), (22)-(24)"
    narrow = laws_table(_laws(), width=50).splitlines()
    assert narrow[0] == "name      label / source"
    assert narrow[1] == "nussbaum  Nussbaum law (paper)" and narrow[2] == "          Yan, He & Wei, Eq. (19), (22)-(24)"
    assert all(len(line) <= 50 for line in narrow)
    assert " ".join(l.strip() for l in narrow[4:]) == ("a tiny example law " * 4).strip()


def test_out_checks_name_a_file_where_a_folder_is_needed_and_back(tmp_path):
    check_out_folder(None)
    check_out_folder(tmp_path / "new")  # not made yet: fine
    a_file = tmp_path / "f"
    a_file.write_text("")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_out_folder(a_file)
    check_out_file(tmp_path / "ref.parquet")
    with pytest.raises(OutputError, match="is a folder, not a file"):
        check_out_file(tmp_path)
    with pytest.raises(OutputError, match=f"cannot create {a_file / 'x.parquet'}: {a_file} is a file, not a folder"):
        check_out_file(a_file / "x.parquet")
