"""Which code flew a campaign: recorded in every plan, manifest and report.

* ``entryguide_version``: set at build time from the git revision by setuptools-scm,
  e.g. ``0.1.dev21+g5abe3b1`` (commit 5abe3b1); a ``.dYYYYMMDD`` suffix means the
  tree that was built had uncommitted changes.
* ``git_revision``: the commit of the git checkout the package runs from (an editable
  install), with ``-dirty`` when its files differ from that commit; for an installed
  build, the commit named in its version; ``None`` when neither is known.
* ``source_sha256``: a hash of every Python file of the package that ran, so it
  identifies the code exactly, committed or not.
* ``kernel_cache_key``: the key of the compiled kernels (:func:`entryguide._jit.cache_key`).
"""
from __future__ import annotations

import re
import subprocess
from functools import lru_cache
from pathlib import Path

try:  # the version written at build time (setuptools-scm), read here, not from the package above
    from entryguide._version import __version__
except ImportError:  # a source tree that was never installed
    __version__ = "0.0"

PACKAGE_DIR = Path(__file__).resolve().parent


def _git(*args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", *args], cwd=PACKAGE_DIR, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None


@lru_cache(maxsize=1)
def git_revision() -> str | None:
    """The commit of the running code (see the module docstring), or None."""
    tracked = _git("ls-files", "--error-unmatch", "__init__.py")  # not a copy inside some other checkout
    if tracked is not None and tracked.returncode == 0:
        head = _git("rev-parse", "HEAD")
        if head is not None and head.returncode == 0 and head.stdout.strip():
            status = _git("status", "--porcelain", "--untracked-files=no", "--", ".")
            dirty = status is None or status.returncode != 0 or bool(status.stdout.strip())
            return head.stdout.strip() + ("-dirty" if dirty else "")
    m = re.search(r"\+g([0-9a-f]{7,40})", __version__)
    return m.group(1) if m else None


@lru_cache(maxsize=1)
def source_sha256() -> str:
    """First 16 hex digits of a SHA-256 over every ``*.py`` file of the package (not _version.py)."""
    from entryguide._jit import tree_digest  # lazy: numba (0.5 s): `import entryguide` (and --help) loads this module

    files = sorted(p for p in PACKAGE_DIR.rglob("*.py") if p.name != "_version.py")
    return tree_digest(PACKAGE_DIR, files)[:16]


def provenance() -> dict:
    """Version, git revision, source hash and kernel cache key of the running code."""
    from entryguide._jit import cache_key  # lazy: numba (0.5 s): `import entryguide` (and --help) loads this module

    return {"entryguide_version": __version__, "git_revision": git_revision(), "source_sha256": source_sha256(),
            "kernel_cache_key": cache_key()}


def describe(record: dict) -> str:
    """One line naming the code of a provenance record (plan, manifest or :func:`provenance`)."""
    return (f"entryguide {record.get('entryguide_version')} (git {record.get('git_revision')}, "
            f"source {record.get('source_sha256')}, kernels {record.get('kernel_cache_key')})")


def python_command(function: str, **kw) -> str:
    """How a campaign started from Python records its command: ``python: entryguide.<function>(<arguments given>)``."""
    args = ", ".join(f"{k}={v!r}" for k, v in kw.items() if v not in (None, False, [], ()))
    return f"python: entryguide.{function}({args})"
