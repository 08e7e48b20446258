"""A compile the kernel cache cannot serve says so on stderr, once; a cache hit says nothing (issue 24, item 8)."""
import os
import subprocess
import sys
import textwrap


def _run(tmp_path, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(tmp_path)}
    env.pop("NUMBA_DISABLE_JIT", None)
    code = "import entryguide_probe as p; print(p.twice(2.0) + p.thrice(1.0))"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)


def _write_probe(folder):
    """A module named like the package's: its kernels compile with entryguide's policy and its keyed cache."""
    (folder / "entryguide_probe.py").write_text(textwrap.dedent("""
        from entryguide._jit import njit

        @njit
        def twice(x):
            return 2.0 * x

        @njit
        def thrice(x):
            return 3.0 * x
        """))


def test_a_cold_compile_is_announced_once_and_a_cached_one_is_silent(tmp_path):
    _write_probe(tmp_path)
    cache = tmp_path / "cache"
    cold = _run(tmp_path, cache)
    assert cold.returncode == 0, cold.stderr
    assert cold.stdout.strip() == "7.0"
    notices = [l for l in cold.stderr.splitlines() if "entryguide: compiling kernels" in l]
    assert len(notices) == 1, cold.stderr  # two kernels compiled, one line
    assert str(cache / "entryguide") in notices[0]
    warm = _run(tmp_path, cache)
    assert warm.returncode == 0 and warm.stdout.strip() == "7.0"
    assert "compiling" not in warm.stderr, warm.stderr


def test_the_notice_says_what_the_last_cold_compile_took_here(tmp_path):
    import json
    import shutil

    _write_probe(tmp_path)
    cache = tmp_path / "cache"
    first = _run(tmp_path, cache)
    assert "never measured on this machine yet" in first.stderr, first.stderr  # nothing recorded before
    record = json.loads((cache / "entryguide" / "last_cold_compile.json").read_text())
    assert record["seconds"] > 0.0
    for folder in (cache / "entryguide").iterdir():  # the compiled code gone, the record kept: compile again
        if folder.is_dir():
            shutil.rmtree(folder)
    again = _run(tmp_path, cache)
    assert f"the last cold compile on this machine took {record['seconds']:.0f} s, {record['utc']}" in again.stderr
