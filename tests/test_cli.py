"""The command line: reports, JSON, files, clean errors with exit code 2."""
import json

import pandas as pd
import pytest
from oracles import fly_constant_bank
from typer.testing import CliRunner

from entryguide.cli import app

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, list(args))


def test_single_report_prints_the_terminal_figures():
    r = invoke("single", "--law", "nussbaum")
    assert r.exit_code == 0, r.output
    for text in ("status               ok", "downrange error", "altitude error", "final time", "time in saturation",
                 "max |drag error|"):
        assert text in r.output


def test_single_json_has_the_documented_keys():
    r = invoke("single", "--law", "hgogl", "--json", "--density-factor", "0.9")
    assert r.exit_code == 0, r.output
    obj = json.loads(r.output)
    for key in ("status", "t_final_s", "h_final_km", "downrange_km", "downrange_error_km", "altitude_error_km",
                "lon_deg", "lat_deg", "along_track_miss_km", "miss_distance_km", "deploy_cause"):
        assert key in obj
    assert obj["density_factor"] == 0.9
    assert obj["status"] == "ok"  # the values of this flight are pinned in tests/test_golden.py
    assert obj["downrange_error_km"] == pytest.approx(obj["downrange_km"] - 723.32, abs=1e-12)
    assert obj["altitude_error_km"] == pytest.approx(obj["h_final_km"] - 10.0, abs=1e-12)


def test_single_out_writes_trajectory_with_units_in_columns(tmp_path):
    r = invoke("single", "--law", "nussbaum", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(tmp_path / "trajectory.parquet")
    for col in ("t_s", "h_km", "v_kms", "gamma_deg", "lon_deg", "lat_deg", "downrange_km", "drag_ms2",
                "drag_ref_ms2", "drag_rate_ms3", "drag_rate_hat_ms3", "bank_deg", "x0_integral_ms", "x2_hat_ms3",
                "u_aux", "nussbaum_x"):
        assert col in df.columns
    assert df["t_s"].is_monotonic_increasing
    assert df["bank_deg"].between(0, 180).all()
    ref = pd.read_parquet(tmp_path / "reference.parquet")
    assert {"t_s", "drag_ref_ms2", "bank_deg"} <= set(ref.columns)


def test_open_loop_constant_bank(tmp_path):
    """--bank-deg 50 flies 50 deg all the way (the trajectory's bank column), and the terminal state is that of
    an independent integration of Eq. (4) at constant bank 50 deg (tests/oracles.py, DOP853)."""
    r = invoke("single", "--law", "open-loop", "--bank-deg", "50", "--json", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    obj = json.loads(r.output)
    assert obj["status"] == "ok"
    bank = pd.read_parquet(tmp_path / "trajectory.parquet")["bank_deg"]
    assert len(bank) > 100 and bank.to_numpy() == pytest.approx(50.0, abs=1e-9)
    t_final, downrange, altitude = fly_constant_bank(50.0)
    assert obj["t_final_s"] == pytest.approx(t_final, abs=1e-6)  # measured 6e-9 s
    assert obj["downrange_km"] == pytest.approx(downrange, abs=1e-6)  # 1 mm (measured 7 micrometres, RK4 at 0.2 s)
    assert obj["h_final_km"] == pytest.approx(altitude, abs=1e-6)


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["single", "--mass-factor", "-1"], "--mass-factor"),
        (["single", "--cd-factor", "0"], "--cd-factor"),
        (["single", "--law", "open-loop", "--bank-deg", "200"], "--bank-deg"),
        (["single", "--law", "nussbaum", "--bank-deg", "20"], "--bank-deg"),
        (["single", "--law", "foo"], "--law"),
        (["montecarlo", "--runs", "0", "--out", "OUT"], "montecarlo.runs"),
        (["montecarlo", "--runs", "5", "--law", "bogus", "--out", "OUT"], "--law"),
        (["montecarlo", "--runs", "5", "--workers", "0", "--out", "OUT"], "--workers"),
        (["montecarlo", "--resume"], "--resume"),
        (["single", "--from", "NOWHERE", "--run", "1"], "--from"),
    ],
)
def test_bad_input_exits_2_naming_the_field(tmp_path, args, fragment):
    args = [str(tmp_path / "out") if a == "OUT" else str(tmp_path / "nowhere") if a == "NOWHERE" else a for a in args]
    r = invoke(*args)
    assert r.exit_code == 2, r.output
    assert fragment in r.output
    assert "Traceback" not in r.output
    assert not (tmp_path / "out" / "runs.parquet").exists()
    assert not (tmp_path / "out" / "manifest.json").exists()


def test_bad_config_file_exits_2_with_file_and_line(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[montecarlo]\nruns = 10\n[dispersions.cl]\nlow_pct = 40.0\nhigh_pct = 30.0\n")
    r = invoke("montecarlo", "--config", str(cfg), "--out", str(tmp_path / "o"))
    assert r.exit_code == 2
    assert "bad.toml:3" in r.output and "dispersions.cl" in r.output
    assert not (tmp_path / "o" / "runs.parquet").exists()


def test_montecarlo_then_refly_a_run_exactly(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[montecarlo]\nruns = 12\nchunk_size = 5\n")
    r = invoke("montecarlo", "--config", str(cfg), "--out", str(tmp_path / "mc"), "--no-progress")
    assert r.exit_code == 0, r.output
    assert r.output.splitlines()[0] == f"campaign folder: {tmp_path / 'mc'}"
    assert "Standard deviation" in r.output
    for law in ("nussbaum", "hgogl"):
        rr = invoke("single", "--from", str(tmp_path / "mc"), "--run", "7", "--law", law, "--json")
        assert rr.exit_code == 0, rr.output
        obj = json.loads(rr.output)
        assert obj["matches_stored_run"] is True
        stored = pd.read_parquet(tmp_path / "mc" / "runs.parquet")
        row = stored[(stored["law"] == law) & (stored["run"] == 7)].iloc[0]
        assert obj["downrange_error_km"] == row["downrange_error_km"]
    bad = invoke("single", "--from", str(tmp_path / "mc"), "--run", "12")
    assert bad.exit_code == 2 and "--run" in bad.output


def test_resume_with_different_options_is_refused(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[montecarlo]\nruns = 6\nchunk_size = 3\n")
    assert invoke("montecarlo", "--config", str(cfg), "--out", str(tmp_path / "mc"), "--no-progress").exit_code == 0
    r = invoke("montecarlo", "--resume", "--out", str(tmp_path / "mc"), "--seed", "5")
    assert r.exit_code == 2 and "--seed gives montecarlo.seed = 5, the campaign has 20190425" in r.output, r.output
    other = tmp_path / "other.toml"
    other.write_text("[montecarlo]\nruns = 6\nchunk_size = 2\n")
    r = invoke("montecarlo", "--resume", "--out", str(tmp_path / "mc"), "--config", str(other))
    assert r.exit_code == 2 and f"--config {other} gives montecarlo.chunk_size = 2, the campaign has 3" in r.output
    assert len(r.output.splitlines()) == 1
    # options that agree with the campaign are accepted (no seed given: the campaign's own seed holds)
    for agreeing in (["--runs", "6"], ["--config", str(cfg)], ["--law", "nussbaum", "--law", "hgogl"]):
        ok = invoke("montecarlo", "--resume", "--out", str(tmp_path / "mc"), "--no-progress", *agreeing)
        assert ok.exit_code == 0, ok.output
        assert "nothing left to fly" in ok.output


def test_reference_export(tmp_path):
    """The figures the command prints (docs/model.md quotes them) are those of the file it writes."""
    import re

    import pyarrow.parquet as pq

    r = invoke("reference", "--out", str(tmp_path / "ref.parquet"))
    assert r.exit_code == 0, r.output
    table = pq.read_table(tmp_path / "ref.parquet")
    frame = table.to_pandas()
    assert len(frame) > 1000
    m = re.fullmatch(r"reference bank (\S+) deg at entry -> (\S+) deg at V_f; nominal miss \S+ m downrange, \S+ m "
                     r"altitude; V_f at (\S+) s, the table to (\S+) s; (\d+) rows -> .*\n", r.output)
    assert m, r.output
    meta = table.schema.metadata
    assert float(m[1]) == round(float(meta[b"bank_at_entry_deg"]), 4) and float(m[2]) == round(
        float(meta[b"bank_at_v_final_deg"]), 4)
    assert float(m[4]) == round(frame["t_s"].iloc[-1], 1) and int(m[5]) == len(frame)
    t_vf = float(m[3])  # where the reference's drag meets the nominal's at V_f: inside the table, before its end
    assert 0.0 < t_vf < frame["t_s"].iloc[-1] - 10.0


def test_from_cannot_be_combined_with_other_inputs(tmp_path):
    out = tmp_path / "mc"
    assert invoke("montecarlo", "--runs", "3", "--out", str(out), "--no-progress").exit_code == 0
    r = invoke("single", "--from", str(out), "--run", "1", "--density-factor", "1.1")
    assert r.exit_code == 2 and "--density-factor" in r.output and "--from" in r.output


def test_resume_by_other_code_is_reported(tmp_path):
    from entryguide.io import read_json, write_json

    out = tmp_path / "mc"
    assert invoke("montecarlo", "--runs", "3", "--out", str(out), "--no-progress").exit_code == 0
    plan = read_json(out / "campaign.json")
    plan["git_revision"] = "0123abc"
    write_json(plan, out / "campaign.json")
    r = invoke("montecarlo", "--resume", "--out", str(out), "--no-progress")
    assert r.exit_code == 0 and "warning: the campaign was started by entryguide" in r.output and "0123abc" in r.output


# ------------------------------------------------------ messages and help -----

def test_help_reads_cleanly_at_80_columns():
    import typer.main

    group = typer.main.get_command(app)
    narrow = CliRunner(env={"COLUMNS": "80"})
    top = narrow.invoke(app, ["--help"]).output
    for name in group.commands:
        assert f"  {name} " in top
    commands = top.split("Commands:")[1]
    assert "..." not in commands and "…" not in commands  # command summaries are not cut
    for name, command in group.commands.items():
        text = narrow.invoke(app, [name, "--help"]).output
        assert max(len(line) for line in text.splitlines()) <= 80, (name, text)
        assert "…" not in text and "<bool>" not in text, (name, text)
        for param in command.params:
            if param.param_type_name != "option":
                continue
            assert param.help, (name, param.name)  # every option is described
            for opt in param.opts + param.secondary_opts:
                assert opt in text, (name, opt)
    single_help = narrow.invoke(app, ["single", "--help"]).output
    assert "Guidance law, a name listed by `entryguide laws` (default: nussbaum;" in " ".join(single_help.split())
    mc_help = " ".join(narrow.invoke(app, ["montecarlo", "--help"]).output.split())
    assert "Law to fly, a name listed by `entryguide laws`; repeat for several, or `all`" in mc_help
    assert "Show a progress bar" in mc_help


@pytest.mark.parametrize(
    "args,line",
    [
        (["single", "--law", "foo"], "error: --law: unknown law 'foo'; allowed: "),  # the names: below
        (["montecarlo", "--law", "open-loopp"], "error: --law: unknown law 'open-loopp' (did you mean 'open-loop'?); allowed: "),
        (["montecarlo", "--runs", "1e3"], "error: --runs (montecarlo.runs): must be an integer in [1, 1e+07] runs, got '1e3'"),
        (["montecarlo", "--runs", "abc"], "error: --runs (montecarlo.runs): must be an integer in [1, 1e+07] runs, got 'abc'"),
        (["compare-laws", "--workers", "two"], "error: --workers: must be in [1, "),
        (["single", "--cd-factor", "x"], "error: --cd-factor: must be a number in [0.01, 100], got 'x'"),
        (["montecarlo", "--bogus"], "error: No such option: --bogus"),
        (["single", "--json", "true"], "error: Got unexpected extra argument"),
        (["report"], "error: Missing argument"),
        (["nosuch"], "error: No such command 'nosuch'"),
        (["single", "--mass-factor", "1e-300"], "error: --mass-factor: must be in [0.01, 100], got 1e-300"),
    ],
)
def test_parser_and_value_errors_are_one_line(args, line):
    r = invoke(*args)
    assert r.exit_code == 2, r.output
    assert r.output.startswith(line) and len(r.output.splitlines()) == 1, r.output


def test_unknown_law_error_lists_every_law_a_user_may_fly():
    """Whatever laws are registered: the message names each flyable one (not the internal linear-bank)."""
    from entryguide.plugin.registry import USER_LAWS

    r = invoke("single", "--law", "foo")
    assert r.exit_code == 2
    allowed = r.output.strip().split("allowed: ")[1].split(", ")
    assert allowed == list(USER_LAWS) and "linear-bank" not in allowed


def test_out_errors_come_before_anything_else(tmp_path):
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    r = invoke("single", "--out", str(afile))
    assert r.exit_code == 2 and r.output == f"error: --out: {afile} is a file, not a folder\n"
    r = invoke("montecarlo", "--runs", "2", "--out", str(afile))
    assert r.exit_code == 2 and r.output == f"error: --out: {afile} is a file, not a folder\n"  # no 'campaign folder'
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "x").write_text("x")
    r = invoke("montecarlo", "--runs", "2", "--out", str(busy))
    assert r.exit_code == 2 and r.output.startswith("error: --out:") and len(r.output.splitlines()) == 1
    deep = str(tmp_path / ("d/" * 1500))  # pathlib's mkdir recursed once per level: a RecursionError traceback
    for command in (["single"], ["montecarlo", "--runs", "2"]):
        r = invoke(*command, "--out", deep)
        assert r.exit_code == 2 and r.output.startswith("error: --out: a path of 15") and "too deep" in r.output
        assert len(r.output.splitlines()) == 1 and len(r.output) < 500
    assert not (tmp_path / "d").exists()  # refused before anything was made or flown


@pytest.mark.parametrize("option", ["--backend", "--scheduler", "--config", "--out"])
def test_a_huge_value_is_never_echoed_whole(tmp_path, option):
    """Whatever the option, the error line stays short (its middle cut) and names the option."""
    huge = "x" * 100_000
    extra = ["--backend", "dask"] if option == "--scheduler" else []
    r = invoke("montecarlo", "--runs", "2", *extra, option, huge)
    assert r.exit_code == 2 and r.output.startswith("error: ") and len(r.output.splitlines()) == 1, r.output[:300]
    assert len(r.output) <= 401 + len("error: ") + 40, len(r.output)


@pytest.fixture(scope="module")
def finished(compare_folder):
    """A small compare-laws folder (the session's, tests/conftest.py), copied fresh for every test that damages it."""
    return compare_folder


def _damaged(finished, tmp_path, name):
    import shutil

    folder = tmp_path / "cmp"
    shutil.copytree(finished, folder)
    path = folder / name
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    return folder, path


def test_a_damaged_runs_table_is_named_with_its_fix(finished, tmp_path):
    folder, path = _damaged(finished, tmp_path, "runs.parquet")
    for args in (["report", str(folder)], ["report", str(folder), "--fly-nominal"]):
        r = invoke(*args)
        assert r.exit_code == 2 and len(r.output.splitlines()) == 1 and "Traceback" not in r.output, r.output
        assert r.output.startswith(f"error: {path} is damaged (")
        assert r.output.endswith(f"; rebuild it with: entryguide compare-laws --resume --out {folder}\n")
    r = invoke("compare-laws", "--resume", "--out", str(folder), "--no-progress")  # the advice works
    assert r.exit_code == 0, r.output
    assert invoke("report", str(folder)).exit_code == 0


def test_a_damaged_part_is_called_damaged_not_missing(finished, tmp_path):
    first = sorted((finished / "parts" / "hgogl").glob("runs-0000000-*.parquet"))[0]  # holds run 3
    folder, path = _damaged(finished, tmp_path, str(first.relative_to(finished)))
    r = invoke("single", "--from", str(folder), "--run", "3", "--law", "hgogl")
    assert r.exit_code == 2 and len(r.output.splitlines()) == 1, r.output
    assert r.output.startswith(f"error: {path} is damaged (") and "missing" not in r.output
    assert r.output.endswith(f"; re-fly it with: entryguide compare-laws --resume --out {folder}\n")
    r = invoke("compare-laws", "--resume", "--out", str(folder), "--no-progress")
    assert r.exit_code == 0, r.output
    again = invoke("single", "--from", str(folder), "--run", "3", "--law", "hgogl", "--json")
    assert again.exit_code == 0 and json.loads(again.output)["matches_stored_run"] is True
    path.unlink()
    r = invoke("single", "--from", str(folder), "--run", "3", "--law", "hgogl")
    assert r.exit_code == 2 and "not flown yet" in r.output and "missing" in r.output


@pytest.mark.parametrize("name,fix", [
    ("nominal/hgogl.parquet", "fly the nominal cases again with: entryguide report {folder} --fly-nominal"),
    ("manifest.json", "rebuild it with: entryguide compare-laws --resume --out {folder}"),
    ("campaign.json", "the campaign's plan is lost: fly it again into a new folder"),
])
def test_other_damaged_campaign_files_are_named_with_their_fix(finished, tmp_path, name, fix):
    folder, path = _damaged(finished, tmp_path, name)
    r = invoke("report", str(folder))
    assert r.exit_code == 2 and len(r.output.splitlines()) == 1, r.output
    assert r.output.startswith(f"error: {path} is damaged (") and r.output.endswith(fix.format(folder=folder) + "\n")


@pytest.mark.parametrize("args", [["report"], ["single", "--run", "0", "--from"], ["sensitivity"]])
def test_a_huge_folder_name_is_one_short_line(args):
    r = invoke(*args, "y" * 100_000)
    assert r.exit_code == 2 and r.output.startswith("error: ") and len(r.output.splitlines()) == 1, r.output[:300]
    assert len(r.output) < 500


def test_laws_listing_fits_the_terminal_and_keeps_every_source_whole():
    """`entryguide laws` at 80 columns: no line wider, each law's name, label and whole source (rewrapped) in it;
    wide enough, one row per law."""
    import entryguide

    laws = entryguide.list_laws()
    narrow = CliRunner(env={"COLUMNS": "80"}).invoke(app, ["laws"]).output
    assert max(len(line) for line in narrow.splitlines()) <= 80, narrow
    flat = " ".join(narrow.split())
    for law in laws:
        assert f"{law.name} {' '.join(law.label.split())} {' '.join(law.source.split())}" in flat, law.name
    wide = CliRunner(env={"COLUMNS": "400"}).invoke(app, ["laws"]).output.splitlines()
    assert len(wide) == len(laws) + 1 and wide[0].split() == ["name", "label", "source"]
    assert [line.split()[0] for line in wide[1:]] == [law.name for law in laws]
    assert all(line.rstrip().endswith(law.source) for line, law in zip(wide[1:], laws))


def test_a_file_where_a_folder_is_wanted_is_named_as_such(tmp_path):
    """A plain file given as a campaign folder, or in --out's path, is called a file, not a missing folder;
    nothing is designed or written."""
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    for args in (["report", str(afile)], ["sensitivity", str(afile)]):
        r = invoke(*args)
        assert r.exit_code == 2 and r.output == f"error: {afile}: a file, not a campaign folder\n", args
    r = invoke("single", "--from", str(afile), "--run", "0")
    assert r.exit_code == 2 and r.output == f"error: --from: {afile}: a file, not a campaign folder\n"
    r = invoke("report", str(tmp_path / "nowhere"))
    assert r.exit_code == 2 and r.output == f"error: {tmp_path / 'nowhere'}: no such campaign folder\n"
    inside = afile / "ref.parquet"
    r = invoke("reference", "--out", str(inside))
    assert r.exit_code == 2 and r.output == f"error: --out: cannot create {inside}: {afile} is a file, not a folder\n"
    r = invoke("reference", "--out", str(tmp_path))
    assert r.exit_code == 2 and r.output == f"error: --out: {tmp_path} is a folder, not a file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_laws_listing_piped_keeps_one_row_per_law(monkeypatch):
    """No COLUMNS and no terminal (``entryguide laws | grep ...``): whole rows, not wrapped at a fallback width."""
    import os

    import entryguide
    from entryguide.report.terminal import laws_table

    def no_terminal(*args):
        raise OSError("not a terminal")

    monkeypatch.delenv("COLUMNS", raising=False)
    monkeypatch.setattr(os, "get_terminal_size", no_terminal)
    laws = entryguide.list_laws()
    lines = laws_table(laws).splitlines()
    assert len(lines) == len(laws) + 1 and all(line.endswith(law.source) for line, law in zip(lines[1:], laws))
