"""What the commands print and write beside the API's results: terminal reports, JSON, the laws table.

The commands that import it have loaded numba (the configuration and the laws) already; pandas and
pyarrow load in the functions that write parquet or read a campaign, so that `single` runs without them.
"""
from __future__ import annotations

import dataclasses
import errno
import math
import shutil
import textwrap
from pathlib import Path

from entryguide.config.model import DISPERSED, FACTOR_NAMES
from entryguide.errors import OutputError
from entryguide.flight.reference import build_reference
from entryguide.provenance import describe, provenance

SINGLE_JSON_KEYS = (
    "status", "t_final_s", "h_final_km", "v_final_kms", "downrange_km", "downrange_error_km", "altitude_error_km",
    "crossrange_km", "lon_deg", "lat_deg", "gamma_final_deg", "saturation_time_s", "max_abs_drag_error_ms2",
    "t_activation_s", "along_track_miss_km", "miss_distance_km", "peak_decel_g", "t_peak_decel_s",
    "peak_dynamic_pressure_kpa", "t_peak_dynamic_pressure_s", "h_peak_dynamic_pressure_km", "peak_heat_rate_wcm2",
    "t_peak_heat_rate_s", "h_peak_heat_rate_km", "heat_load_jcm2", "temperature_final_k", "mach_final",
    "dynamic_pressure_final_pa", "in_deploy_box", "deploy_cause",
)


def laws_table(laws, width: int | None = None) -> str:
    """The `entryguide laws` listing of :func:`entryguide.list_laws`: a row per law when the rows fit in
    ``width`` characters (default: ``COLUMNS`` when set, else the terminal's; unbounded when the output
    is no terminal, so that ``entryguide laws | grep`` gets whole rows), else the label beside the
    name and the source wrapped under it."""
    width = width or shutil.get_terminal_size(fallback=(10**6, 24)).columns
    rows = [(law.name, law.label, law.source) for law in laws]
    w0 = max(len("name"), *(len(r[0]) for r in rows))
    w1 = max(len("label"), *(len(r[1]) for r in rows))
    if w0 + w1 + 4 + max(len(r[2]) for r in rows) <= width:
        return "\n".join(f"{a:<{w0}}  {b:<{w1}}  {c}" for a, b, c in [("name", "label", "source"), *rows])
    lines = [f"{'name':<{w0}}  label / source"]
    for a, b, c in rows:
        lines.append(f"{a:<{w0}}  {b}")
        lines += textwrap.wrap(c, max(width, w0 + 26), initial_indent=" " * (w0 + 2),
                               subsequent_indent=" " * (w0 + 2), break_on_hyphens=False)
    return "\n".join(lines)


def check_out_folder(out) -> None:
    """``--out`` of `single` must be a folder (or not exist yet): checked before anything flies."""
    if out is None:
        return
    from entryguide.io import check_output_path  # lazy: pandas, pyarrow (0.3 s): not for single without --out

    check_output_path(out)
    if Path(out).exists() and not Path(out).is_dir():
        raise OutputError(errno.ENOTDIR, f"‹out›: {out} is a file, not a folder")


def check_out_file(out) -> None:
    """``--out`` of `reference` must be a file whose folder exists or can be made: checked before anything
    is designed (a folder there, or a file where a folder of its path should be, is an OutputError)."""
    from entryguide.io import check_output_path  # lazy: pandas, pyarrow (0.3 s): not for single without --out

    check_output_path(out)
    out = Path(out)
    if out.is_dir():
        raise OutputError(errno.EISDIR, f"‹out›: {out} is a folder, not a file")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(errno.ENOTDIR, f"‹out›: cannot create {out}: {parent} is a file, not a folder")
            break


def mismatches(flight, stored: dict) -> list[tuple[str, object, object]]:
    """(field, stored, flown) of every stored field of a run that the re-flown ``flight`` gives otherwise (exactly:
    nan equals nan); a field the flight does not give (its draws, its bounds) is not one it flies."""
    out = []
    for key, b in stored.items():
        if key not in flight.terminal:
            continue
        a = flight.terminal[key]
        if isinstance(a, float) and math.isnan(a) and isinstance(b, float) and math.isnan(b):
            continue
        if a != b:
            out.append((key, b, a))
    return out


def matches(flight, stored: dict) -> bool:
    """True when every stored field of the run equals the re-flown one exactly (:func:`mismatches`)."""
    return not mismatches(flight, stored)


def mismatch_text(flight, stored: dict, limit: int = 3) -> str:
    """The fields that differ, with the stored and flown values and their difference (the first ``limit``)."""
    rows = mismatches(flight, stored)
    parts = []
    for key, b, a in rows[:limit]:
        diff = f", difference {a - b:+.3g}" if isinstance(a, (int, float)) and isinstance(b, (int, float)) else ""
        parts.append(f"{key} stored {b!r}, flown {a!r}{diff}")
    more = f" (and {len(rows) - limit} more fields)" if len(rows) > limit else ""
    return "; ".join(parts) + more


def _finite_or_none(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def not_flown(config) -> list[str]:
    """What ``config`` disperses that `single` does not fly (it flies the undispersed set-up with the factors
    given): the dispersions beyond the four plant factors, the atmosphere's perturbation, sensor noise."""
    out = []
    for spec in DISPERSED:
        if spec.name in config.dispersions and spec.name not in FACTOR_NAMES:
            what = ("entry-state dispersions" if spec.name.startswith("entry_") else
                    "sensor errors" if spec.section == "sensors" else f"{spec.name.replace('_', ' ')} dispersion")
            if what not in out:
                out.append(what)
    if config.atmosphere.model != "none":
        out.append(f"{config.atmosphere.model} atmosphere perturbation")
    s = config.sensors
    if s.drag_noise_ms2 > 0 or s.lift_noise_ms2 > 0:
        out.append("accelerometer noise")
    return out


NOT_FLOWN_FIX = "to fly a campaign's run with them: entryguide single --from DIR --run N"


def single_json(flight, stored: dict | None = None, skipped: list[str] | None = None) -> dict:
    """The `--json` object: terminal values, reversals, law and factors (and the match with a stored run);
    ``not_flown``: what the configuration disperses that this flight did not fly (``skipped``).

    Non-finite values (e.g. the activation time of a run that never activated) are null.
    """
    obj = {k: _finite_or_none(flight.terminal[k]) for k in SINGLE_JSON_KEYS}
    obj["reversals"] = int(flight.terminal["reversals"])
    obj["reversal_times_s"] = list(flight.terminal.get("reversal_times_s", []))
    obj["law"] = flight.law
    obj.update({f"{k}_factor": v for k, v in dataclasses.asdict(flight.factors).items()})
    obj["not_flown"] = list(skipped or [])
    if stored is not None:
        obj["run"] = int(stored["run"])
        obj["matches_stored_run"] = matches(flight, stored)
        obj["mismatched_fields"] = [key for key, _, _ in mismatches(flight, stored)]
    return obj


def _reversals_text(t: dict) -> str:
    n = int(t["reversals"])
    times = t.get("reversal_times_s", [])
    if not n:
        return "none"
    shown = ", ".join(f"{x:.1f}" for x in times)
    more = f" (times of the first {len(times)})" if len(times) < n else ""
    return f"{n}, at {shown} s{more}" if times else str(n)


def single_report(flight, stored: dict | None = None, written: list | None = None,
                  skipped: list[str] | None = None) -> str:
    """The short terminal report of `entryguide single` (``stored``: the campaign row it re-flies,
    with ``flown_by``; ``skipped``: what the configuration disperses that the flight did not fly)."""
    setup = flight.setup
    t = flight.terminal
    f = flight.factors
    act = "never" if math.isnan(t["t_activation_s"]) else f"at {t['t_activation_s']:.2f} s"
    lines = [
        f"law {flight.law}   factors: mass {f.mass:.4f}  density {f.density:.4f}  CL {f.cl:.4f}  CD {f.cd:.4f}",
        f"status               {t['status']}",
        f"final time           {t['t_final_s']:.3f} s   (v = {t['v_final_kms'] * 1e3:.1f} m/s)",
        f"downrange error      {t['downrange_error_km']:+.4f} km   (flown {t['downrange_km']:.4f} km, "
        f"target {setup.targets.downrange_km:g} km)",
        f"altitude error       {t['altitude_error_km']:+.4f} km   (final {t['h_final_km']:.4f} km, "
        f"target {setup.targets.altitude_final_km:g} km)",
        f"crossrange           {t['crossrange_km']:+.3f} km   (lon {t['lon_deg']:.4f} deg, lat {t['lat_deg']:.4f} deg)",
        f"from the target      {t['along_track_miss_km']:+.3f} km along the track (+: past it), "
        f"{t['miss_distance_km']:.3f} km away",
        f"time in saturation   {t['saturation_time_s']:.2f} s",
        f"max |drag error|     {t['max_abs_drag_error_ms2']:.4f} m/s^2   (feedback on {act})",
        f"peak deceleration    {t['peak_decel_g']:.3f} g   (at {t['t_peak_decel_s']:.1f} s; Earth g)",
        f"peak dyn. pressure   {t['peak_dynamic_pressure_kpa']:.3f} kPa   (at {t['t_peak_dynamic_pressure_s']:.1f} s, "
        f"{t['h_peak_dynamic_pressure_km']:.2f} km)",
        f"peak heat rate       {t['peak_heat_rate_wcm2']:.2f} W/cm^2   (at {t['t_peak_heat_rate_s']:.1f} s, "
        f"{t['h_peak_heat_rate_km']:.2f} km; heat load {t['heat_load_jcm2']:.0f} J/cm^2; "
        f"stagnation point, Sutton-Graves, nose radius {setup.vehicle.nose_radius_m:g} m)",
        f"at the end           Mach {t['mach_final']:.3f} (T {t['temperature_final_k']:.1f} K), dynamic pressure "
        f"{t['dynamic_pressure_final_pa']:.1f} Pa: "
        + ("inside" if t["in_deploy_box"] else "outside") + " the deploy box (Mach "
        f"{setup.targets.deploy.mach_min:g}-{setup.targets.deploy.mach_max:g}, "
        f"{setup.targets.deploy.dynamic_pressure_min_pa:g}-{setup.targets.deploy.dynamic_pressure_max_pa:g} Pa, "
        f"h >= {setup.targets.deploy.altitude_min_km:g} km)",
        f"bank reversals       {_reversals_text(t)}",
    ]
    if skipped:
        lines.append(f"not flown            {', '.join(skipped)}: single flies the undispersed set-up with the "
                     f"factors given; {NOT_FLOWN_FIX}")
    if stored is not None:
        if matches(flight, stored):
            lines.append(f"re-flown run {int(stored['run'])}: matches the stored terminal values: yes, every field "
                         "exactly")
        else:
            lines.append(f"re-flown run {int(stored['run'])}: matches the stored terminal values: NO: "
                         f"{mismatch_text(flight, stored)}; campaign flown by {stored['flown_by']}, re-flown by "
                         f"{describe(provenance())}")
    if written:
        lines.append("wrote " + " and ".join(str(p) for p in written))
    return "\n".join(lines)


def write_single_outputs(out: Path, flight, with_reference: bool = True) -> list[Path]:
    """trajectory.parquet (and the reference it tracked) into ``out``; returns the files written."""
    from entryguide.io import write_parquet  # lazy: pandas, pyarrow (0.3 s): not for single without --out

    meta = {"law": flight.law, "factors": dataclasses.asdict(flight.factors), "terminal": flight.terminal}
    written = [write_parquet(flight.trajectory, Path(out) / "trajectory.parquet", meta)]
    if with_reference:
        written.append(write_parquet(build_reference(flight.setup).to_frame(), Path(out) / "reference.parquet"))
    return written


def write_reference(ref, out: Path) -> Path:
    """The reference profile of `entryguide reference` as parquet."""
    from entryguide.io import write_parquet  # lazy: pandas, pyarrow (0.3 s): not for single without --out

    return write_parquet(ref.to_frame(), out, {"bank_at_entry_deg": ref.bank_high_deg,
                                                "bank_at_v_final_deg": ref.bank_low_deg})


def campaign_report(campaign) -> str:
    """The statistics table and one line of figures printed at the end of `entryguide montecarlo`."""
    from entryguide.analysis.stats import terminal_text  # lazy: pandas (0.3 s): not for single

    m = campaign.manifest
    n = m["workers"]
    workers = f"{n} worker" + ("s" if n != 1 else "")
    if m.get("backend") == "dask":
        workers += " on " + (f"Dask at {m['scheduler']}" if m.get("scheduler") else "a local Dask cluster")
    flown = m.get("runs_flown_this_invocation") or 0
    total = m["runs"] * len(m["laws"])
    if not flown:
        this_call = "nothing left to fly"
    else:  # a resume or a growth flies part of the campaign: its time and rate are this call's, said so
        part = "" if flown == total else f" (of {total}; the rest flown before)"
        this_call = f"{flown} law runs{part} in {m['wall_time_s']:.2f} s, {m['runs_per_s']:.0f} runs/s"
    folder = campaign.folder
    return (
        terminal_text(campaign.summary)
        + f"\n{m['runs']} runs x {len(m['laws'])} law{'s' if len(m['laws']) != 1 else ''}, seed {m['root_seed']}, {workers}; this call flew "
        f"{this_call}\n"
        + f"results: {folder / 'runs.parquet'}, {folder / 'summary.csv'}, "
        f"{folder / 'summary.md'}, {folder / 'manifest.json'}"
    )
