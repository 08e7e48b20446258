"""--resume on a folder a campaign was killed in before it saved its plan (only its lock file there): the defaults
must not silently fly another campaign (found by a kill -9 in the first seconds of a mars-realistic campaign)."""
from typer.testing import CliRunner

from entryguide.campaign.store import LOCK_FILE
from entryguide.cli import app


def _resume(folder, *extra):
    return CliRunner().invoke(app, ["montecarlo", "--resume", "--out", str(folder), "--no-progress", *extra])


def test_it_names_the_command_that_started_it_and_flies_nothing(tmp_path):
    folder = tmp_path / "killed"
    folder.mkdir()
    started = "entryguide montecarlo --config configs/mars-realistic.toml --runs 3000 --out killed"
    (folder / LOCK_FILE).write_text(f"pid 12345: {started}\n")
    r = _resume(folder)
    assert r.exit_code == 2 and len(r.output.splitlines()) == 1, r.output
    assert r.output == (f"error: --resume: {folder} holds no campaign: it was stopped before its plan was saved "
                        f"(started by: {started}); run that command again\n")
    assert [p.name for p in folder.iterdir()] == [LOCK_FILE]


def test_without_a_recorded_command_it_says_to_start_it_again(tmp_path):
    folder = tmp_path / "killed"
    folder.mkdir()
    r = _resume(folder)
    assert r.exit_code == 2, r.output
    assert r.output.endswith("was stopped before its plan was saved; run the command that started it again, "
                             "without --resume\n")


def test_with_its_options_given_it_starts_the_campaign(tmp_path):
    folder = tmp_path / "killed"
    folder.mkdir()
    (folder / LOCK_FILE).write_text("pid 12345: entryguide montecarlo --runs 4 --out killed\n")
    r = _resume(folder, "--runs", "4", "--law", "hgogl")
    assert r.exit_code == 0, r.output
    assert "no campaign had started" in r.output and (folder / "runs.parquet").exists()
