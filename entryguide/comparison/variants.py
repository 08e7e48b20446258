"""Variants on the same draws: modified set-ups of a law, flown on a campaign's paired draws.

A :class:`Variant` names a law and the changes to the campaign's set-up it flies with (section ->
field -> value, applied with ``dataclasses.replace``, so a variant is plain data that a report can
print and a file can store).  :func:`fly_variants` flies a list of them on the same draws (in
chunks, optionally on worker processes; results do not depend on the number of workers) and
:func:`variant_summary` condenses each to one table row.  A study's extras (an ablation, tuned gains)
and the ideal loop store theirs in ``<folder>/variants/<name>.parquet``; ``report`` reads them back
and flies nothing.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.campaign.backends import LocalBackend
from entryguide.campaign.plan import campaign_inputs
from entryguide.campaign.store import held_lock_fds
from entryguide.config.model import Setup
from entryguide.flight.reference import Reference
from entryguide.flight.simulate import fly_entry, fly_many, terminal_table
from entryguide.io import parquet_metadata, read_parquet, write_parquet
from entryguide.plugin.registry import REGISTRY
from entryguide.plugin.registry import get as get_law

VARIANTS_DIR = "variants"
#: the ablation, the tuned gains and the ideal loop fly on the campaign's first this many draws (paired
#: with the same runs of the campaign), so a report's cost does not grow with a large campaign
VARIANT_RUNS = 1000
ABLATION = "ablation"


@dataclass(frozen=True)
class Variant:
    """One law flown with changes to the campaign set-up."""

    key: str  #: short identifier (for look-ups)
    name: str  #: row label
    law: str  #: a registered law's name
    changes: dict = field(default_factory=dict)  #: {section: {field: value}} applied to the set-up
    note: str = ""  #: how to say the changes, if not field by field

    def setup(self, base: Setup) -> Setup:
        """``base`` with this variant's changes."""
        return apply_changes(base, self.changes)

    def describe(self) -> str:
        """The changes as text ("-" for none)."""
        if self.note:
            return self.note
        items = [f"{s}.{k} = {v!r}" for s, values in self.changes.items() for k, v in values.items()]
        return "; ".join(items) if items else "-"


def apply_changes(base: Setup, changes: dict) -> Setup:
    """``base`` with ``changes`` ({section: {field: value}}; a law's name for its parameters)."""
    setup = base
    for section, values in changes.items():
        if section in REGISTRY:  # a law's parameters (setup.laws.<law>)
            setup = setup.with_law(section, **values)
        else:
            setup = dataclasses.replace(setup, **{section: dataclasses.replace(getattr(setup, section), **values)})
    return setup


def _fly_task(_context, task):
    _, setup, law, reference, factors = task
    out, _, _ = fly_many(setup, law, factors, reference)
    return terminal_table(setup, out, law)


def variant_inputs(config):
    """``campaign_inputs`` of the campaign's first :data:`VARIANT_RUNS` runs: (setup, reference, draws, inputs)."""
    setup, reference, draws, inputs = campaign_inputs(config)
    n = min(len(draws), VARIANT_RUNS)
    return setup, reference, draws.iloc[:n], inputs[:n]


def same_runs(runs: pd.DataFrame, flown: pd.DataFrame) -> pd.DataFrame:
    """The rows of the campaign's ``runs`` whose run index is among the ``flown`` variant rows."""
    return runs[runs["run"].isin(flown["run"].unique())]


def fly_variants(variants: list[Variant], base: Setup, reference: Reference, draws: pd.DataFrame,
                 factors: np.ndarray, workers=1, chunk_size: int = 250) -> pd.DataFrame:
    """Fly every variant on every draw; one row per (variant, run) with the terminal values.

    ``draws`` carries the ``run`` column of ``factors``' rows.  ``workers`` > 1 flies the chunks
    on that many local worker processes (entryguide.campaign.backends: forked where possible, gone with
    the campaign process); an open backend (the campaign's Dask cluster, from
    :func:`entryguide.comparison.extras.fly_extras`) flies them there.  The result is the same.
    """
    tasks = []
    for i, v in enumerate(variants):
        setup = v.setup(base)
        for a in range(0, len(factors), chunk_size):
            tasks.append(((i, a), setup, v.law, reference, factors[a:a + chunk_size]))
    results = {}
    from tqdm import tqdm  # lazy: 6 ms that a report built from stored variants does without

    # a bar on a terminal (tqdm turns itself off when stderr is not one): the extras of a report take a while
    bar = tqdm(total=len(variants) * len(factors), desc=f"{len(variants)} variant(s)", unit="run", disable=None,
               leave=False, mininterval=0.5)

    def done(task, rows):
        results[task[0]] = rows
        bar.update(len(task[4]))

    try:
        runner = workers if hasattr(workers, "run") else LocalBackend(workers if len(tasks) > 1 else 1, held_lock_fds())
        runner.run(_fly_task, None, tasks, done)
    finally:
        bar.close()
    frames = []
    for i, v in enumerate(variants):
        for a in range(0, len(factors), chunk_size):
            df = pd.DataFrame(results[(i, a)])
            df.insert(0, "run", draws["run"].to_numpy()[a:a + chunk_size])
            df.insert(0, "law", v.law)
            df.insert(0, "variant", v.key)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def fly_variant_nominals(variants: list[Variant], base: Setup, reference: Reference) -> dict[str, dict]:
    """Each variant's nominal flight (no dispersion) on ``base`` (the single-case set-up): terminal values."""
    keys = ("status", "downrange_error_km", "altitude_error_km", "saturation_time_s")
    out = {}
    for v in variants:
        t = fly_entry(v.setup(base), v.law, reference=reference).terminal
        out[v.key] = {k: t[k] for k in keys}
    return out


def variant_summary(flown: pd.DataFrame, variants: list[Variant], runs: pd.DataFrame | None = None) -> list[dict]:
    """One row per variant: status count, downrange and altitude mean and std, mean saturation time,
    the largest value of its law's monitor column (``Law.monitor``; statistics over runs with status ok); with the campaign's ``runs`` (bounds columns), the
    downrange miss beyond the bound (median, p99) and the altitude residual over the floor (std)."""
    bounds = None
    if runs is not None and "downrange_bound_km" in runs.columns:
        bounds = runs.drop_duplicates("run").set_index("run")[["downrange_bound_km", "altitude_floor_km"]]
    rows = []
    for v in variants:
        sub = flown[flown["variant"] == v.key]
        ok = sub[sub["status"] == "ok"]
        dr, alt = ok["downrange_error_km"].to_numpy(), ok["altitude_error_km"].to_numpy()
        row = {"key": v.key, "variant": v.name, "law": v.law, "changes": v.describe(), "runs": len(sub), "ok": len(ok),
               "downrange_mean_km": _mean(dr), "downrange_std_km": _std(dr), "altitude_mean_km": _mean(alt),
               "altitude_std_km": _std(alt), "saturation_time_mean_s": _mean(ok["saturation_time_s"].to_numpy()),
               "monitor_max": _column_max(sub, get_law(v.law).monitor)}
        if bounds is not None:
            b = bounds.loc[ok["run"]]
            excess = np.abs(dr) - np.abs(b["downrange_bound_km"].to_numpy())
            row["excess_median_km"] = float(np.median(excess)) if len(excess) else math.nan
            row["excess_p99_km"] = float(np.percentile(excess, 99)) if len(excess) else math.nan
            row["residual_std_km"] = _std(alt - b["altitude_floor_km"].to_numpy())
        rows.append(row)
    return rows


def _column_max(df: pd.DataFrame, column: str) -> float:
    """Largest value of a column that only some laws report (nan where absent)."""
    return float(df[column].max()) if column and column in df.columns and df[column].notna().any() else math.nan


def _mean(x: np.ndarray) -> float:
    return float(np.mean(x)) if len(x) else math.nan


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) > 1 else math.nan


def variants_path(folder: Path, name: str = ABLATION) -> Path:
    return Path(folder) / VARIANTS_DIR / f"{name}.parquet"


def store_variants(folder: Path, flown: pd.DataFrame, variants: list[Variant], nominal: dict, fingerprint: str,
                   name: str = ABLATION) -> Path:
    """Write a flown variant set with its definitions and nominal flights (parquet metadata)."""
    meta = {"fingerprint": fingerprint, "nominal": nominal,
            "variants": [dataclasses.asdict(v) for v in variants]}
    return write_parquet(flown, variants_path(folder, name), meta)


def load_variants(folder: Path, name: str = ABLATION):
    """(flown rows, variants, nominal terminal values) of a stored set, or None if absent."""
    path = variants_path(folder, name)
    if not path.exists():
        return None
    meta = parquet_metadata(path)
    variants = [Variant(**v) for v in meta["variants"]]
    return read_parquet(path), variants, meta["nominal"], meta.get("fingerprint")
