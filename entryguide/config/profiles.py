"""Files of density-ratio profiles a configuration names: read, validated, resampled and hashed.

A profiles file (``[atmosphere.perturbation] model = "profiles"``) holds an ``altitude_km`` column and
one column of density ratios per profile (CSV or parquet); it is read once where a configuration is
checked and where a campaign starts, and its bytes' SHA-256 is recorded so that a campaign never flies
an edited file unnoticed.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from entryguide.errors import ConfigError


@dataclass(frozen=True)
class Profiles:
    """Density-ratio profiles resampled on a uniform altitude grid: ratios (n_alt, n_profiles)."""

    h0_m: float
    dh_m: float
    ratios: np.ndarray
    names: tuple


#: nodes of a resampled profile at most (0.01 km over 1000 km)
MAX_PROFILE_NODES = 100_000


@lru_cache(maxsize=8)
def file_sha256(path: str) -> str:
    """SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=8)
def read_profiles(path: str, where: str = "") -> Profiles:
    """Read, validate and resample a file of density-ratio profiles (CSV or parquet).

    The file has an ``altitude_km`` column (strictly increasing) and one column of
    positive density ratios per profile (as exported from Mars-GRAM or the Mars
    Climate Database, divided by the exponential model).  They are resampled linearly
    on a uniform grid of the file's smallest altitude spacing.  Errors are ConfigErrors
    naming the file and what is wrong.
    """
    import pandas as pd  # lazy: pandas (0.3 s), for a profile file only; every command reads a configuration

    field = "atmosphere.perturbation.file"
    p = Path(path)
    try:
        if p.suffix.lower() in (".parquet", ".pq"):
            df = pd.read_parquet(p)
        else:
            df = pd.read_csv(p, comment="#")
    except FileNotFoundError:
        raise ConfigError(field, f"no such file: {p}", where) from None
    except Exception as exc:  # unreadable or malformed table
        raise ConfigError(field, f"{p} is not a readable CSV or parquet table ({type(exc).__name__})", where) from None
    if "altitude_km" not in df.columns:
        raise ConfigError(field, f"{p} has no altitude_km column (columns: {list(df.columns)[:8]})", where)
    others = [c for c in df.columns if c != "altitude_km"]
    if not others:
        raise ConfigError(field, f"{p} has no profile column besides altitude_km", where)
    try:
        alt = df["altitude_km"].to_numpy(float)
        ratios = df[others].to_numpy(float)
    except (TypeError, ValueError):
        raise ConfigError(field, f"{p}: altitudes and ratios must be numbers", where) from None
    if len(alt) < 2 or not np.all(np.isfinite(alt)) or not np.all(np.diff(alt) > 0):
        raise ConfigError(field, f"{p}: altitude_km must be finite and strictly increasing", where)
    if not np.all(np.isfinite(ratios)) or not np.all(ratios > 0):
        bad = others[int(np.argmax(~(np.isfinite(ratios) & (ratios > 0)).all(axis=0)))]
        raise ConfigError(field, f"{p}: density ratios must be finite and > 0 (column {bad!r})", where)
    dh = float(np.min(np.diff(alt)))
    n_nodes = math.ceil((alt[-1] - alt[0]) / dh - 1e-9) + 1  # the grid reaches the file's top altitude
    if n_nodes > MAX_PROFILE_NODES:
        raise ConfigError(field, f"{p}: altitude spacing {dh:.3g} km is too fine for {alt[-1] - alt[0]:.6g} km of "
                          f"profile (resampled on the smallest spacing: {n_nodes} nodes, at most {MAX_PROFILE_NODES})",
                          where)
    grid = alt[0] + dh * np.arange(n_nodes)  # above the file's top (less than one spacing) the last value holds
    resampled = np.column_stack([np.interp(grid, alt, ratios[:, j]) for j in range(ratios.shape[1])])
    return Profiles(float(alt[0]) * 1e3, dh * 1e3, resampled, tuple(others))


def check_profile_coverage(profiles: Profiles, setup, where: str = "", entry_offset_km: float = 0.0) -> None:
    """The profiles must cover the flight's altitudes: from 5 km below the target altitude to the
    highest entry altitude the draws can give (``entry_offset_km`` above the entry interface)."""

    lo_km = profiles.h0_m / 1e3
    hi_km = lo_km + (profiles.ratios.shape[0] - 1) * profiles.dh_m / 1e3
    need_lo = max(0.0, setup.targets.altitude_final_km - 5.0)
    need_hi = setup.entry.altitude_km + entry_offset_km
    tol_km = 1e-6  # resampling rounds the file's altitudes
    if lo_km > need_lo + tol_km or hi_km < need_hi - tol_km:
        upto = "the entry interface" + (f" + {entry_offset_km:g} km of entry-altitude dispersion"
                                         if entry_offset_km else "")
        raise ConfigError("atmosphere.perturbation.file", f"profiles cover {lo_km:g}-{hi_km:g} km; the flight needs "
                          f"{need_lo:g}-{need_hi:g} km (target altitude - 5 km to {upto})", where)
