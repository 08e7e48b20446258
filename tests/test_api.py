"""The Python API: its examples run, it imports light, it passes arguments through, and it fails cleanly."""
import doctest
import subprocess
import sys
import tempfile
import warnings

import numpy as np
import pandas as pd
import pytest

import entryguide
from entryguide import api
from entryguide.model import Factors, Setup
from entryguide.simulate import fly_entry

PUBLIC = ["fly", "run_campaign", "open_campaign", "build_report", "analyse_sensitivity", "list_laws",
          "design_reference"]


def test_every_public_function_has_a_numpydoc_docstring_with_an_example():
    for name in PUBLIC:
        doc = getattr(entryguide, name).__doc__
        assert "Returns\n    -------" in doc and "Examples\n    --------" in doc and ">>> " in doc, name
        if "(" in doc.split("\n")[0] or name in ("fly", "run_campaign"):
            assert "Parameters\n    ----------" in doc, name


def test_the_docstring_examples_run(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the examples' folders go under tmp_path
    monkeypatch.chdir(tmp_path)
    result = doctest.testmod(api, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=True)
    assert result.failed == 0
    assert result.attempted >= 27  # every example line of the seven functions ran


def test_import_is_light():
    code = ("import sys, entryguide\n"
            "funcs = [getattr(entryguide, n) for n in " + repr(PUBLIC) + "]\n"
            "heavy = {'numba', 'pandas', 'numpy', 'dask', 'distributed', 'scipy', 'pyarrow'} & set(sys.modules)\n"
            "print(sorted(heavy))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_fly_passes_every_factor_to_its_own_plant_parameter():
    flight = entryguide.fly("hgogl", mass_factor=1.03, density_factor=0.9, cl_factor=1.2, cd_factor=0.85)
    direct = fly_entry(Setup(), "hgogl", Factors(mass=1.03, density=0.9, cl=1.2, cd=0.85))
    assert pd.Series(flight.terminal).equals(pd.Series(direct.terminal))  # nan equals nan here
    assert flight.factors == direct.factors
    swapped = fly_entry(Setup(), "hgogl", Factors(mass=1.03, density=0.9, cl=0.85, cd=1.2))
    assert flight.terminal["downrange_km"] != swapped.terminal["downrange_km"]
    assert flight.trajectory is None


def test_fly_reads_a_config_file(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[numerics]\nrecord_step_s = 2.0\n\n[observer]\nobserver_gain_eps = 1.5\n")
    a = entryguide.fly("nussbaum", config=cfg, trajectory=True)
    assert np.allclose(np.diff(a.trajectory["t_s"].to_numpy()[:10]), 2.0)
    assert a.setup.observer.observer_gain_eps == 1.5
    b = fly_entry(Setup(), "nussbaum")
    assert a.terminal["downrange_km"] != b.terminal["downrange_km"]  # another observer, another flight


@pytest.mark.parametrize("kwargs,field", [  # named by the keyword argument (the command line: by its option)
    ({"mass_factor": -1.0}, "mass_factor"),
    ({"cd_factor": 0.0}, "cd_factor"),
    ({"law": "nope"}, "law"),
    ({"law": "nussbaum", "bank_deg": 20.0}, "bank_deg"),
    ({"law": "open-loop", "bank_deg": 200.0}, "bank_deg"),
    ({"config": 3}, "config"),
])
def test_fly_raises_the_clis_clean_errors(kwargs, field):
    with pytest.raises(entryguide.ConfigError, match=f"^{field}") as info:
        entryguide.fly(**kwargs)
    assert isinstance(info.value, entryguide.Error)


def test_list_laws_is_the_registry_in_order():
    from entryguide import laws as registry

    infos = entryguide.list_laws()
    assert [i.name for i in infos] == list(registry.USER_LAWS)
    nussbaum = next(i for i in infos if i.name == "nussbaum")
    assert nussbaum.feedback and "alpha1" in nussbaum.parameters


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("api") / "c"
    messages = []
    campaign = entryguide.run_campaign(out, runs=12, laws=["hgogl", "nussbaum"], seed=5, save_trajectories=True,
                                       workers=2, log=messages.append)
    return campaign, messages


def test_run_campaign_returns_runs_and_summary_and_logs_the_folder(saved):
    campaign, messages = saved
    assert messages[0] == f"campaign folder: {campaign.folder}"
    assert campaign.complete and campaign.laws == ("hgogl", "nussbaum") and campaign.n_runs == 12
    assert len(campaign.runs) == 24 and campaign.seed == 5
    row = campaign.summary[(campaign.summary["law"] == "hgogl") & (campaign.summary["quantity"] == "altitude_error_km")]
    ok = campaign.runs[(campaign.runs["law"] == "hgogl") & (campaign.runs["status"] == "ok")]["altitude_error_km"]
    assert row["mean"].iloc[0] == pytest.approx(ok.mean(), rel=1e-12) and row["n_ok"].iloc[0] == len(ok)
    opened = entryguide.open_campaign(campaign.folder)
    pd.testing.assert_frame_equal(opened.runs, campaign.runs)
    pd.testing.assert_frame_equal(opened.summary, campaign.summary, check_exact=False, rtol=1e-15)
    assert "12 runs x hgogl, nussbaum, complete" in repr(opened)


def test_saved_trajectory_equals_a_reflown_one_at_common_times(saved):
    campaign, _ = saved
    stored = campaign.trajectory(7, "nussbaum")  # every 1 s
    again = campaign.refly(7, "nussbaum", trajectory=True).trajectory  # every 0.4 s
    common = np.intersect1d(stored["t_s"].round(9), again["t_s"].round(9))
    assert len(common) > 50
    a = stored.set_index(stored["t_s"].round(9)).loc[common]
    b = again.set_index(again["t_s"].round(9)).loc[common]
    assert np.array_equal(a["h_km"].to_numpy(), b["h_km"].to_numpy())
    assert np.array_equal(a["bank_deg"].to_numpy(), b["bank_deg"].to_numpy())
    assert campaign.refly(7, "nussbaum").terminal["downrange_km"] == campaign.stored_run(7, "nussbaum")["downrange_km"]


def test_campaign_errors_are_clean(saved, tmp_path):
    campaign, _ = saved
    with pytest.raises(entryguide.ConfigError, match="^run: must be in \\[0, 11\\]"):
        campaign.refly(12)
    with pytest.raises(entryguide.ConfigError, match="^law: 'open-loop' was not flown"):
        campaign.refly(1, "open-loop")
    with pytest.raises(entryguide.CampaignError, match="already holds a campaign"):
        entryguide.run_campaign(campaign.folder, runs=12)
    with pytest.raises(entryguide.CampaignError, match="no such campaign folder"):
        entryguide.open_campaign(tmp_path / "nothing")
    with pytest.raises(entryguide.ConfigError, match="^resume: needs out"):
        entryguide.run_campaign(resume=True)
    with pytest.raises(entryguide.CampaignError, match="^resume: runs gives montecarlo.runs = 13, the campaign has 12"):
        entryguide.run_campaign(campaign.folder, runs=13, resume=True)
    with pytest.raises(entryguide.ConfigError, match="^backend: must be one of local, dask"):
        entryguide.run_campaign(tmp_path / "x", backend="mpi")
    assert not (tmp_path / "x").exists()


def test_an_unfinished_campaign_opens_but_has_no_results_yet(saved, tmp_path):
    import shutil

    campaign, _ = saved
    copy = tmp_path / "unfinished"
    shutil.copytree(campaign.folder, copy)
    (copy / "manifest.json").unlink()
    opened = entryguide.open_campaign(copy)
    assert not opened.complete and opened.manifest == {}
    assert opened.stored_run(3, "hgogl")["run"] == 3
    with pytest.raises(entryguide.CampaignError, match="not finished; complete it with: entryguide montecarlo --resume"):
        opened.runs
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # resuming with the same code warns about nothing
        done = entryguide.run_campaign(copy, resume=True)
    assert done.complete and done.manifest["runs_flown_this_invocation"] == 0


def test_run_campaign_with_report_owns_the_folder_through_the_report(tmp_path):
    campaign = entryguide.run_campaign(tmp_path / "r", runs=6, laws="nussbaum", workers=1, report=True)
    assert (campaign.folder / "report.md").exists() and (campaign.folder / "nominal" / "nussbaum.parquet").exists()
    assert campaign.manifest["command"].startswith("python: entryguide.run_campaign(out=")
