"""Backends: the Dask backend flies the same parts as the local one, resumes across backends, survives lost
workers, loads the kernels from the keyed cache, leaves no process behind; and the options' clean errors.

Every cluster here is started by the test on the loopback interface (127.0.0.1).
"""
import filecmp
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from entryguide.campaign.plan import plan_with
from entryguide.campaign.run import run_campaign
from entryguide.campaign.store import part_path
from entryguide.cli import app
from entryguide.config.parse import config_from_dict
from entryguide.errors import CampaignError, ConfigError

runner = CliRunner()


def _needs_dask():
    return pytest.importorskip("distributed", reason="the Dask backend needs the extra: pip install -e '.[dask]'")


def small(runs=40, chunk=10, **mc):
    return config_from_dict({"montecarlo": {"runs": runs, "chunk_size": chunk, **mc}})


def same_files(a: Path, b: Path) -> list[str]:
    """The files of campaign folder ``a`` (parts and results) that differ in ``b``, byte for byte."""
    names = [p.relative_to(a) for p in sorted((a / "parts").rglob("*.parquet"))]
    names += [Path(n) for n in ("runs.parquet", "summary.csv", "summary.md")]
    assert len(names) > 3
    return [str(n) for n in names if not filecmp.cmp(a / n, b / n, shallow=False)]


@pytest.fixture(scope="module")
def local_baseline(default_campaign):
    """small() flown by one local worker: the session's default campaign (tests/conftest.py)."""
    return default_campaign


@pytest.fixture(scope="module")
def cluster():
    """A Dask cluster of two worker processes on the loopback interface, as a user's existing cluster."""
    distributed = _needs_dask()
    import logging

    from entryguide.campaign.backends import LOCAL_SCHEDULER

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, scheduler_kwargs=LOCAL_SCHEDULER,
                                  silence_logs=logging.CRITICAL) as c:
        yield c


# ------------------------------------------------------------- identical -----

def test_local_dask_cluster_flies_the_same_parts_as_local_processes(tmp_path, local_baseline):
    _needs_dask()
    res = run_campaign(plan_with(small()), tmp_path / "d", workers=2, backend="dask", progress=False)
    assert same_files(local_baseline.folder, res.folder) == []
    pd.testing.assert_frame_equal(local_baseline.runs, res.runs)
    m = res.manifest
    assert (m["backend"], m["scheduler"], m["workers"]) == ("dask", None, 2)
    assert m["fingerprint"] == local_baseline.manifest["fingerprint"]


def test_existing_cluster_at_an_address(tmp_path, local_baseline, cluster):
    res = run_campaign(plan_with(small()), tmp_path / "s", backend="dask", scheduler=cluster.scheduler_address,
                       progress=False)
    assert same_files(local_baseline.folder, res.folder) == []
    assert (res.manifest["backend"], res.manifest["scheduler"]) == ("dask", cluster.scheduler_address)


def test_existing_cluster_flies_the_realistic_campaign_as_local_processes(tmp_path, cluster):
    """Every dispersion of mars-realistic-fixed-vf.toml (a Gauss-Markov density tabulated per run, accelerometer noise,
    navigation errors) and the flight-like loop (1 Hz guidance, actuator, reversals): the same files."""
    import dataclasses

    from entryguide.config.parse import load_config

    cfg = load_config(Path(__file__).resolve().parents[2] / "configs" / "mars-realistic-fixed-vf.toml")
    cfg = dataclasses.replace(cfg, montecarlo=dataclasses.replace(cfg.montecarlo, runs=12, chunk_size=4))
    local = run_campaign(plan_with(cfg), tmp_path / "l", workers=1, progress=False)
    dask = run_campaign(plan_with(cfg), tmp_path / "d", backend="dask", scheduler=cluster.scheduler_address,
                        progress=False)
    assert same_files(local.folder, dask.folder) == []
    assert (local.runs["status"] == "ok").all() and local.runs["reversals"].max() > 0


def _kernel_stats():
    """On a worker: where its batch kernel came from (flying one run first if it has flown none)."""
    from entryguide._jit import cache_dir
    from entryguide.core.contract import kernel_functions
    from entryguide.core.loop_plain import plain_loop
    from entryguide.plugin.registry import get

    fly_batch = plain_loop(kernel_functions(get("hgogl").law)).fly_batch  # the build the paper's hgogl runs fly

    if not fly_batch.stats.cache_hits and not fly_batch.stats.cache_misses:
        import numpy as np

        from entryguide.config.model import Setup
        from entryguide.flight.reference import build_reference
        from entryguide.flight.simulate import fly_many

        fly_many(Setup(), "hgogl", np.ones((1, 4)), build_reference(Setup()))
    stats = fly_batch.stats
    return str(stats.cache_path), sum(stats.cache_hits.values()), sum(stats.cache_misses.values()), str(cache_dir())


def test_dask_workers_load_the_kernels_from_the_keyed_cache(tmp_path, cluster):
    from distributed import Client

    from entryguide._jit import cache_dir

    run_campaign(plan_with(small(runs=4, chunk=2)), tmp_path / "k", backend="dask",
                 scheduler=cluster.scheduler_address, progress=False)
    with Client(cluster.scheduler_address, set_as_default=False) as client:
        stats = client.run(_kernel_stats)
    assert len(stats) == 2
    for path, hits, misses, folder in stats.values():
        assert folder == str(cache_dir())  # the same key folder as this process
        assert Path(path).is_relative_to(cache_dir()) and hits >= 1 and misses == 0, (path, hits, misses)


def test_the_extras_fly_on_the_campaigns_cluster_as_on_local_processes(cluster, monkeypatch):
    """fly_extras on a Dask backend opens it once and flies every batch there: the same rows as one local process."""
    import numpy as np

    from entryguide.campaign.backends import DaskBackend, check_backend
    from entryguide.comparison import extras, variants
    from entryguide.config.model import Setup
    from entryguide.flight.reference import build_reference

    setup = Setup()
    reference = build_reference(setup)
    factors = np.array([[1.0, 1.0, 1.0, 1.0], [1.05, 0.8, 0.7, 1.3], [0.95, 1.2, 1.3, 0.7]])
    draws = pd.DataFrame({"run": [0, 1, 2]})
    batch = [variants.Variant("base", "default gains", "hgogl"),
             variants.Variant("eps", "observer eps x2", "nussbaum", {"observer": {"observer_gain_eps": 0.85}})]
    local = variants.fly_variants(batch, setup, reference, draws, factors, workers=1, chunk_size=2)
    flown = []

    def steps(folder, plan, studies):  # one step that flies the batch on what fly_extras hands it
        return [("batch", "a batch", lambda workers, say: flown.append(
            (workers, variants.fly_variants(batch, setup, reference, draws, factors, workers, chunk_size=2))))]

    monkeypatch.setattr(extras, "extra_steps", steps)
    extras.fly_extras(Path("."), None, 2, backend=check_backend("dask", scheduler=cluster.scheduler_address))
    extras.fly_extras(Path("."), None, 2, backend=check_backend("local", workers=2))
    (on_cluster, remote), (on_local, here) = flown
    assert isinstance(on_cluster, DaskBackend) and on_local == 2  # local: a pool of that many per batch
    pd.testing.assert_frame_equal(remote, local)
    pd.testing.assert_frame_equal(here, local)


def _pretend_other_code():
    import entryguide.campaign.backends as b

    b.code_identity = lambda: ("0" * 16, "py0.0-numba0.0-" + "0" * 16)


def _restore_code():
    import importlib

    import entryguide.campaign.backends as b

    importlib.reload(b)


def test_a_worker_running_other_code_is_refused(tmp_path, cluster):
    from distributed import Client

    with Client(cluster.scheduler_address, set_as_default=False) as client:
        client.run(_pretend_other_code)
        try:
            with pytest.raises(CampaignError, match="runs other entryguide code .* install the same entryguide"):
                run_campaign(plan_with(small(runs=4, chunk=2)), tmp_path / "o", backend="dask",
                             scheduler=cluster.scheduler_address, progress=False)
        finally:
            client.run(_restore_code)
    assert not (tmp_path / "o" / "manifest.json").exists() and not (tmp_path / "o" / "parts").exists()


def _delete_results_and(folder: Path, parts: list[tuple[str, int, int]]) -> None:
    for name in ("runs.parquet", "summary.csv", "summary.md", "manifest.json"):
        (folder / name).unlink()
    for law, a, b in parts:
        part_path(folder, law, a, b).unlink()


@pytest.mark.parametrize("first,then", [("local", "dask"), ("dask", "local")])
def test_resume_across_backends(tmp_path, local_baseline, first, then):
    _needs_dask()
    res = run_campaign(plan_with(small()), tmp_path / "r", workers=2, backend=first, progress=False)
    _delete_results_and(res.folder, [("nussbaum", 10, 20), ("hgogl", 0, 10), ("hgogl", 30, 40)])
    again = run_campaign(plan_with(small()), res.folder, workers=2, backend=then, resume=True, progress=False)
    assert again.manifest["runs_flown_this_invocation"] == 30 and again.manifest["backend"] == then
    assert same_files(local_baseline.folder, again.folder) == []


# ----------------------------------------------------------- lost workers -----

def test_worker_killed_mid_campaign_costs_no_run_and_duplicates_none(tmp_path, kill_worker_at, local_baseline):
    _needs_dask()
    killed = kill_worker_at(25)  # the worker flying run 25 SIGKILLs itself, once
    res = run_campaign(plan_with(small()), tmp_path / "k", workers=2, backend="dask", progress=False)
    assert killed.exists()
    assert same_files(local_baseline.folder, res.folder) == []
    assert len(res.runs) == 80 and not res.runs.duplicated(["law", "run"]).any()


def _python(module: str, *args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", module, *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, **kw)


def _parts(folder: Path) -> int:
    return len(list((folder / "parts").rglob("*.parquet"))) if (folder / "parts").exists() else 0


@pytest.mark.slow
def test_worker_sigkilled_from_outside_on_an_existing_cluster(tmp_path, uninterrupted):
    """`dask scheduler` and two `dask worker` processes (no nanny: a killed worker stays dead); one is SIGKILLed
    while `entryguide montecarlo --backend dask --scheduler ADDRESS` flies: the other one finishes the campaign."""
    _needs_dask()
    address, scheduler, workers = _start_cluster(tmp_path, 2)
    procs = [scheduler, *workers]
    try:
        cfg = tmp_path / "c.toml"
        cfg.write_text("[montecarlo]\nruns = 200\nchunk_size = 10\n")
        out = tmp_path / "killed"
        campaign = subprocess.Popen([sys.executable, "-m", "entryguide", "montecarlo", "--config", str(cfg), "--out",
                                     str(out), "--backend", "dask", "--scheduler", address, "--no-progress"],
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        procs.append(campaign)
        deadline = time.time() + 180
        while _parts(out) < 6 and time.time() < deadline and campaign.poll() is None:
            time.sleep(0.02)
        assert campaign.poll() is None, "campaign finished before the kill"
        os.kill(workers[0].pid, signal.SIGKILL)
        output, _ = campaign.communicate(timeout=300)
        assert campaign.returncode == 0, output
        assert "Traceback" not in output and f"on Dask at {address}" in output
        assert same_files(uninterrupted(200, 10).folder, out) == []
    finally:
        for p in procs:
            p.kill()
            p.wait()


def _start_cluster(tmp_path: Path, n_workers: int):
    """`dask scheduler` and ``n_workers`` `dask worker` processes (no nanny: a killed worker stays dead) on
    127.0.0.1; returns (address, scheduler, workers)."""
    sched_file = tmp_path / "scheduler.json"
    loopback = ["--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0"]
    scheduler = _python("distributed.cli.dask_scheduler", *loopback, "--port", "0", "--scheduler-file", str(sched_file))
    deadline = time.time() + 60
    while not sched_file.exists() and time.time() < deadline:
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]
    workers = [_python("distributed.cli.dask_worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                       "--no-nanny", *loopback) for _ in range(n_workers)]
    return address, scheduler, workers


@pytest.mark.slow
def test_a_lost_scheduler_is_a_clean_error_and_resume_completes(tmp_path, monkeypatch, uninterrupted):
    """200 hgogl runs (40 parts with the bounds): the scheduler is killed after 3 parts, well before the end."""
    _needs_dask()
    import threading

    import entryguide.campaign.backends as backends

    monkeypatch.setattr(backends, "CONNECT_TIMEOUT_S", 3.0)  # also how long the client tries to reconnect
    address, scheduler, workers = _start_cluster(tmp_path, 1)
    out = tmp_path / "c"
    try:
        def kill_scheduler():
            deadline = time.time() + 120
            while _parts(out) < 3 and time.time() < deadline:
                time.sleep(0.02)
            scheduler.kill()

        threading.Thread(target=kill_scheduler, daemon=True).start()
        lost = f"^lost the Dask scheduler at {address} \\(.*\\); saved chunks are kept, re-run with resume$"
        with pytest.raises(CampaignError, match=lost):
            run_campaign(plan_with(small(runs=200, chunk=10, laws=["hgogl"])), out, backend="dask",
                         scheduler=address, progress=False)
    finally:
        for p in (scheduler, *workers):
            p.kill()
            p.wait()
    assert _parts(out) >= 3 and not (out / "manifest.json").exists()
    done = run_campaign(plan_with(small(runs=200, chunk=10, laws=["hgogl"])), out, workers=2, resume=True,
                        progress=False)
    assert same_files(uninterrupted(200, 10, ["hgogl"]).folder, done.folder) == []


@pytest.mark.slow
def test_local_dask_cluster_dies_with_its_campaign_and_local_resume_completes(tmp_path, live_group, uninterrupted):
    _needs_dask()
    cfg = tmp_path / "c.toml"
    cfg.write_text("[montecarlo]\nruns = 200\nchunk_size = 10\n")  # 60 parts: killed after 4
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "entryguide", "montecarlo", "--config", str(cfg), "--out", str(out),
                             "--backend", "dask", "--workers", "2", "--no-progress"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 180
    while _parts(out) < 4 and time.time() < deadline:
        time.sleep(0.02)
    assert len(live_group(proc.pid)) >= 3, "the campaign and its two Dask workers"
    os.kill(proc.pid, signal.SIGKILL)  # the campaign process only: nobody tells the workers
    proc.wait()
    deadline = time.time() + 10
    while live_group(proc.pid) and time.time() < deadline:
        time.sleep(0.05)
    assert live_group(proc.pid) == [], "Dask workers outlived their campaign"
    assert not (out / "manifest.json").exists(), "campaign finished before the kill"
    done = subprocess.run([sys.executable, "-m", "entryguide", "montecarlo", "--resume", "--out", str(out),
                           "--no-progress"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert same_files(uninterrupted(200, 10).folder, out) == []


def _children() -> list[str]:
    import psutil

    return [" ".join(p.cmdline()) for p in psutil.Process().children(recursive=True) if p.is_running()
            and p.status() != psutil.STATUS_ZOMBIE]


def test_no_worker_outlives_a_dask_campaign_run_from_python(tmp_path):
    _needs_dask()
    before = _children()
    run_campaign(plan_with(small(runs=4, chunk=2)), tmp_path / "p", workers=2, backend="dask", progress=False)
    left = [c for c in _children() if c not in before and "resource_tracker" not in c]
    assert left == []  # (multiprocessing's resource tracker lives as long as this process, by design)


# -------------------------------------------------------------- options -----

def test_backend_dask_without_dask_exits_2_saying_how_to_install(tmp_path, monkeypatch):
    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # `import distributed` now fails as if not installed
    out = tmp_path / "o"
    for command in ("montecarlo", "compare-laws"):
        r = runner.invoke(app, [command, "--runs", "2", "--backend", "dask", "--out", str(out)])
        assert r.exit_code == 2, r.output
        assert r.output == 'error: --backend: dask is not installed; install the extra with: pip install "entryguide[dask]"\n'
        assert not out.exists()


@pytest.mark.parametrize("args,message", [
    (["--backend", "spark"], "error: --backend: must be one of local, dask, got 'spark'\n"),
    (["--scheduler", "tcp://127.0.0.1:8786"], "error: --scheduler: needs --backend dask\n"),
])
def test_backend_options_are_checked_before_anything_is_written(tmp_path, args, message):
    r = runner.invoke(app, ["montecarlo", "--runs", "2", "--out", str(tmp_path / "o"), *args])
    assert (r.exit_code, r.output) == (2, message)
    assert not (tmp_path / "o").exists()


def test_workers_cannot_be_given_with_a_scheduler(tmp_path):
    _needs_dask()
    r = runner.invoke(app, ["montecarlo", "--runs", "2", "--out", str(tmp_path / "o"), "--backend", "dask",
                            "--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"])
    assert r.exit_code == 2 and r.output.startswith("error: --workers: cannot be combined with --scheduler")
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_is_a_clean_error_and_writes_nothing(tmp_path, monkeypatch):
    _needs_dask()
    import socket

    import entryguide.campaign.backends as backends

    monkeypatch.setattr(backends, "CONNECT_TIMEOUT_S", 2.0)
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "o"
    r = runner.invoke(app, ["montecarlo", "--runs", "2", "--out", str(out), "--backend", "dask", "--scheduler",
                            f"tcp://127.0.0.1:{port}", "--no-progress"])
    assert r.exit_code == 2, r.output
    assert r.output.startswith(f"error: --scheduler: cannot reach a Dask scheduler at tcp://127.0.0.1:{port} (")
    assert len(r.output.splitlines()) == 1 and not out.exists()


def test_scheduler_probe_runs_from_inside_a_running_event_loop(cluster):
    """As in Jupyter, the caller's thread runs an event loop: the probe runs on a loop of its own, and passes."""
    import asyncio

    from entryguide.campaign.backends import probe_scheduler

    async def main():
        probe_scheduler(cluster.scheduler_address, 5.0)  # blocking, as run_campaign calls it
        return "passed"

    assert asyncio.run(main()) == "passed"


def test_check_backend_refuses_bad_values():
    from entryguide.campaign.backends import check_backend

    for kw, field in (({"name": "dask", "scheduler": " "}, "^scheduler: "), ({"name": "local", "workers": 0}, "^workers: ")):
        with pytest.raises(ConfigError, match=field):
            check_backend(**kw)


def test_a_local_campaign_never_imports_dask(tmp_path):
    code = ("import sys\nfrom entryguide.cli import app\n"
            "try:\n    app(['montecarlo', '--runs', '3', '--workers', '1', '--no-progress', '--out', sys.argv[1]])\n"
            "except SystemExit as e:\n    assert e.code == 0, e.code\n"
            "assert not {'dask', 'distributed'} & set(sys.modules), sorted({'dask', 'distributed'} & set(sys.modules))\n"
            "print('no dask')\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip().endswith("no dask"), r.stderr
