"""TOML configuration: parse, validate every field, reject unknown keys.

A configuration file is an overlay on the built-in defaults (which equal
``configs/paper.toml``): every key is optional, unknown keys are errors with a
"did you mean" hint, and every error names the field, its allowed range and
unit, and the file and line where it was found.
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
import stat
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from entryguide.config.design import dimensions, saltelli_base
from entryguide.config.model import (
    DISPERSED,
    DISPERSED_BY_TABLE,
    DISPERSION_CLASSES,
    Actuator,
    AtmospherePerturbation,
    Config,
    EntryState,
    Factors,
    Guidance,
    Lateral,
    MonteCarlo,
    Navigation,
    Numerics,
    Observer,
    Planet,
    Safeguards,
    Sensors,
    Setup,
    Targets,
    Vehicle,
)
from entryguide.config.profiles import check_profile_coverage, file_sha256, read_profiles
from entryguide.errors import ConfigError, excerpt, hint, option
from entryguide.plugin import registry as law_registry

SETUP_SECTIONS = {
    "planet": Planet,
    "vehicle": Vehicle,
    "entry": EntryState,
    "targets": Targets,
    "observer": Observer,
    "safeguards": Safeguards,
    "numerics": Numerics,
    "guidance": Guidance,
    "actuator": Actuator,
    "lateral": Lateral,
    "navigation": Navigation,
}
#: one config section per configurable law, named like the law (the registry's)
LAW_SECTIONS = {name: law_registry.get(name).parameters for name in law_registry.CONFIG_LAWS}
#: sections that switch a model on when they are present without naming its mode
SECTION_SWITCHES = {"actuator": ("model", "second-order"), "lateral": ("reversals", True)}
TOP_LEVEL = tuple(SETUP_SECTIONS) + tuple(LAW_SECTIONS) + ("montecarlo", "dispersions", "sensors", "atmosphere")
SAFEGUARD_PRESETS = {"default": Safeguards(), "paper-literal": Safeguards.paper_literal()}
RK4_STABLE = 2.5  # |lambda| dt below the real-axis RK4 stability limit 2.785, with margin
MAX_STEPS = 2e6  # steps of one flight up to its time limit (bounds the cost of a run)
MAX_CONFIG_BYTES = 1 << 20  # a configuration is a few kB; larger files are refused unread


class _Locator:
    """Finds the line where a dotted key (``section.key``, headers and dotted keys alike) is set."""

    _KEY = r"""(?:[A-Za-z0-9_-]+|"[^"]*"|'[^']*')"""

    def __init__(self, path: str | None, text: str | None):
        self.path = path
        self.lines: dict[str, int] = {}  # dotted key -> first line that sets it or a table below it
        table: list[str] = []
        for number, line in enumerate((text or "").splitlines(), start=1):
            stripped = line.strip()
            header = re.match(rf"^\[\[?\s*({self._KEY}(?:\s*\.\s*{self._KEY})*)\s*\]", stripped)
            if header:
                table = self._split(header.group(1))
                self._mark(table, number)
                continue
            key = re.match(rf"^({self._KEY}(?:\s*\.\s*{self._KEY})*)\s*=", stripped)
            if key:
                self._mark(table + self._split(key.group(1)), number)

    @classmethod
    def _split(cls, dotted: str) -> list[str]:
        return [part.strip().strip("\"'") for part in re.findall(cls._KEY, dotted)]

    def _mark(self, parts: list[str], number: int) -> None:
        for i in range(1, len(parts) + 1):
            self.lines.setdefault(".".join(parts[:i]), number)

    def where(self, section: str, key: str | None = None) -> str:
        if not self.path:
            return ""
        probe = f"{section}.{key}" if key is not None else section
        while probe:  # the key itself, else the nearest table around it
            if probe in self.lines:
                return f"{self.path}:{self.lines[probe]}"
            probe = probe.rpartition(".")[0]
        return self.path


_hint = hint


def _range_text(meta: dict) -> str:
    lo = "(" if meta["lo_open"] else "["
    hi = ")" if meta["hi_open"] or meta["hi"] == math.inf else "]"
    unit = "" if meta["unit"] == "-" else f" {meta['unit']}"
    return f"{lo}{meta['lo']:g}, {meta['hi']:g}{hi}{unit}"


def check_value(name: str, value: Any, f: dataclasses.Field, where: str = "") -> Any:
    """Validate one field value against its declared type, choices and range."""
    meta = f.metadata
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    choices = meta.get("choices")
    if choices == "laws":
        choices = law_registry.CAMPAIGN_LAWS
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(name, f"must be true or false, got {value!r}", where)
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or not value:
            raise ConfigError(name, f"must be a non-empty list of {list(choices)}, got {excerpt(value)}", where)
        for item in value:
            if item not in choices:
                raise ConfigError(name, f"unknown value {excerpt(item)}{_hint(str(item), choices)}; allowed: {list(choices)}", where)
        if len(set(value)) != len(value):
            raise ConfigError(name, f"repeats a value: {excerpt(list(value))}", where)
        return tuple(value)
    if isinstance(default, str) and choices is None:  # free text (a file name)
        if not isinstance(value, str) or len(value) > 4096 or "\0" in value:
            raise ConfigError(name, f"must be a text of at most 4096 characters, got {excerpt(value)}", where)
        return value
    if isinstance(default, str):
        if not isinstance(value, str) or value not in choices:
            raise ConfigError(name, f"unknown value {excerpt(value)}{_hint(str(value), choices)}; allowed: {list(choices)}", where)
        return value
    want_int = isinstance(default, int) and not isinstance(default, bool)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (want_int and not isinstance(value, int)):
        kind = "an integer" if want_int else "a number"
        raise ConfigError(name, f"must be {kind} in {_range_text(meta)}, got {excerpt(value)}", where)
    if isinstance(value, float) and math.isnan(value):
        raise ConfigError(name, f"must be a number in {_range_text(meta)}, got nan", where)
    lo, hi = meta["lo"], meta["hi"]
    below = value <= lo if meta["lo_open"] else value < lo
    above = value >= hi if meta["hi_open"] else value > hi
    if below or above:
        raise ConfigError(name, f"must be in {_range_text(meta)}, got {excerpt(value)}", where)
    return int(value) if want_int else float(value)


def build_dataclass(cls, values: dict, section: str, base=None, loc: _Locator | None = None):
    """An instance of ``cls`` from ``base`` (or defaults) overridden by ``values``; validated."""
    loc = loc or _Locator(None, None)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if not isinstance(values, dict):
        raise ConfigError(section, "must be a table of keys", loc.where(section))
    for key in values:
        if key not in fields:
            moved = law_registry.moved_key(section, key)
            if moved is not None:  # a key a law took over from a shared section
                raise ConfigError(f"{section}.{key}", f"is now {moved} (the law's own section)", loc.where(section, key))
            raise ConfigError(f"{section}.{key}", f"unknown key{_hint(key, fields)}; allowed: {sorted(fields)}",
                              loc.where(section, key))
    checked = {
        key: check_value(f"{section}.{key}", value, fields[key], loc.where(section, key))
        for key, value in values.items()
    }
    base = base if base is not None else cls()
    return dataclasses.replace(base, **checked)


def validate_setup(setup: Setup, where=lambda section, key=None: "", mc_eps: float | None = None) -> None:
    """Cross-field checks: each law's own (``Law.check_parameters``: Hurwitz matrices, RK4 stability of its
    modes, its safeguards), F0 of the observer and its RK4 stability, the guidance cycles, the deploy box."""
    ob, dt = setup.observer, setup.numerics.step_s
    if not bool(np.all(np.real(np.roots([1.0, ob.h1, ob.h2])) < 0.0)):
        raise ConfigError("observer.h1/h2", "F0 is not Hurwitz (need h1 > 0, h2 > 0)", where("observer"))
    cycle = setup.guidance.cycle_s  # a cycle shorter than the step: every cycle instant a step of its own
    if 0.0 < cycle < dt:
        raise ConfigError("guidance.cycle_s", f"must be 0 (a continuous law) or at least numerics.step_s = {dt:g} s, "
                          f"got {cycle:g}", where("guidance", "cycle_s"))
    for spec in law_registry.REGISTRY.values():
        problem = spec.check(setup, RK4_STABLE)
        if problem is not None:  # (key of the law's section, or "section.key" of a shared one; message)
            key, message = problem
            section, _, name = key.rpartition(".") if "." in key else (spec.name, "", key)
            raise ConfigError(f"{section}.{name}", message, where(section, name))
        name = spec.law.cycle_parameter  # a law's own guidance cycle (fnpeg's cycle_s), likewise
        value = getattr(spec.default_parameters(setup), name) if name is not None and spec.configurable else None
        if value is not None and 0.0 < value < dt:
            raise ConfigError(f"{spec.name}.{name}", f"must be at least numerics.step_s = {dt:g} s, got {value:g}",
                              where(spec.name, name))
    for eps, field in ((ob.observer_gain_eps, "observer.observer_gain_eps"), (mc_eps, "montecarlo.observer_gain_eps")):
        if eps is None:
            continue
        # the modes of s^2 + (h1/eps) s + h2/eps^2 are those of s^2 + h1 s + h2 over eps (eps^2 may underflow)
        fastest = float(np.max(np.abs(np.roots([1.0, ob.h1, ob.h2])))) / eps
        if fastest * dt > RK4_STABLE:
            raise ConfigError(field, f"observer mode {fastest:.3g} 1/s is too fast for step_s = {dt:g} s "
                              f"(need |lambda| step <= {RK4_STABLE}); raise epsilon or lower numerics.step_s",
                              where(field.split(".")[0], field.split(".")[1]))
    box = setup.targets.deploy
    if box.mach_min >= box.mach_max or box.dynamic_pressure_min_pa >= box.dynamic_pressure_max_pa:
        raise ConfigError("targets.deploy", f"the box must have mach_min < mach_max and dynamic_pressure_min_pa < "
                          f"dynamic_pressure_max_pa, got Mach [{box.mach_min:g}, {box.mach_max:g}], "
                          f"[{box.dynamic_pressure_min_pa:g}, {box.dynamic_pressure_max_pa:g}] Pa",
                          where("targets.deploy"))
    check_trigger_window(box, setup, where)
    steps = setup.targets.time_limit_s / dt
    if steps > MAX_STEPS:
        raise ConfigError("numerics.step_s", f"targets.time_limit_s / step_s = {steps:.3g} steps; at most {MAX_STEPS:.0e} "
                          "(raise the step or lower the time limit)", where("numerics", "step_s"))
    if setup.numerics.record_step_s < dt:
        raise ConfigError("numerics.record_step_s", f"must be >= numerics.step_s = {dt:g} s",
                          where("numerics", "record_step_s"))
    if setup.targets.speed_final_ms >= setup.entry.speed_kms * 1e3:
        raise ConfigError("targets.speed_final_ms", "must be below the entry speed", where("targets", "speed_final_ms"))


WINDOW_KEYS = {"speed": ("speed_min_ms", "speed_max_ms"), "mach": ("mach_window_min", "mach_window_max"),
               "dynamic_pressure": ("dynamic_pressure_window_min_pa", "dynamic_pressure_window_max_pa")}


def check_trigger_window(box, setup: Setup, where) -> None:
    """Each of the range trigger's windows must be a window (min < max), used or not; the speed window of a range
    trigger must lie below the entry speed."""
    for low_key, high_key in WINDOW_KEYS.values():
        low, high = getattr(box, low_key), getattr(box, high_key)
        if not low < high:
            raise ConfigError(f"targets.deploy.{low_key}", f"must be below {high_key} = {high:g}, got {low:g}",
                              where("targets.deploy", low_key))
    high_key = WINDOW_KEYS[box.window][1]
    high = box.window_range()[1]
    if box.trigger == "range" and box.window == "speed" and high >= setup.entry.speed_kms * 1e3:
        raise ConfigError(f"targets.deploy.{high_key}", f"must be below the entry speed "
                          f"{setup.entry.speed_kms * 1e3:g} m/s, got {high:g}", where("targets.deploy", high_key))


def check_design(config: Config, field: str, where: str = "") -> None:
    """A Saltelli design needs runs = N (D + 2), N a power of 2, for its D inputs."""
    if config.montecarlo.sampling != "saltelli":
        return

    d = len(dimensions(config))
    runs = config.montecarlo.runs
    if saltelli_base(runs, d) is None:
        most = next(f for f in dataclasses.fields(MonteCarlo) if f.name == "runs").metadata["hi"]
        sizes = [2**k * (d + 2) for k in range(1, 64) if 2**k * (d + 2) <= most]  # N >= 2, within montecarlo.runs
        nearest = [s for s in sizes if s < runs][-1:] + [s for s in sizes if s > runs][:1]
        raise ConfigError(field, f"with sampling = \"saltelli\" over {d} inputs, runs must be N x {d + 2} with N a "
                          f"power of 2 (the nearest: {' or '.join(map(str, nearest))}), got {runs}", where)


def validate_dispersion(spec_, d, where: str = "") -> None:
    """A dispersion must describe a proper distribution (of positive factors, for a factor)."""
    field = spec_.table
    u = spec_.unit
    low, high, mean, sigma = (getattr(d, f"{k}_{u}") for k in ("low", "high", "mean", "sigma"))
    if d.distribution in ("uniform", "truncnormal") and not low < high:
        raise ConfigError(field, f"needs low_{u} < high_{u}, got [{low:g}, {high:g}]", where)
    if d.distribution in ("normal", "truncnormal") and not sigma > 0.0:
        raise ConfigError(f"{field}.sigma_{u}", f"must be > 0 for {d.distribution}, got {sigma:g}", where)
    if spec_.kind == "factor" and d.distribution == "normal" and mean - 6.0 * sigma <= -100.0:
        raise ConfigError(field, "a normal this wide can draw a non-positive factor; use truncnormal", where)
    if d.distribution == "truncnormal":
        from scipy.stats import norm  # lazy: 0.5 s that every configuration without a truncnormal does without

        a = (low - mean) / sigma
        b = (high - mean) / sigma
        if norm.cdf(b) - norm.cdf(a) < 1e-9:
            raise ConfigError(field, "truncation interval holds no probability mass", where)


def config_from_dict(data: dict, source: str = "", text: str | None = None, check_runs: bool = True) -> Config:
    """A validated :class:`Config` from a parsed TOML/JSON mapping (overlay on the defaults).

    ``check_runs=False`` leaves the Saltelli design's run count unchecked: a command line that gives
    a run count checks the design with its count instead (:func:`entryguide.campaign.plan.plan_with`)."""
    loc = _Locator(source or None, text)
    base = Config()
    for key in data:
        if key not in TOP_LEVEL:
            raise ConfigError(key, f"unknown section{_hint(key, TOP_LEVEL)}; allowed: {list(TOP_LEVEL)}", loc.where(key))
    parts, preset = _setup_sections(data, base, loc)
    setup = Setup(**parts, laws=law_registry.LawParameters(**_law_sections(data, base, preset, loc)))
    mc = build_dataclass(MonteCarlo, data.get("montecarlo", {}), "montecarlo", base.montecarlo, loc)
    validate_setup(setup, loc.where, mc.observer_gain_eps)
    dispersions, sensors = _dispersions_and_sensors(data, base, loc)
    atmosphere = _atmosphere(data, base, setup, source, loc, dispersions)
    config = Config(setup=setup, dispersions=dispersions, montecarlo=mc, atmosphere=atmosphere, sensors=sensors)
    if check_runs:
        check_design(config, "montecarlo.runs", loc.where("montecarlo", "runs"))
    _check_combinations(setup, dispersions, sensors, loc)
    return Config(setup=setup, dispersions=dispersions, montecarlo=mc, atmosphere=atmosphere, sensors=sensors,
                  source=source or base.source)


def _setup_sections(data: dict, base: Config, loc) -> tuple[dict, str | None]:
    """The set-up's sections of ``data`` over ``base``'s, each built and checked: ({section: dataclass}, the
    ``[safeguards] preset`` named or None)."""
    parts = {}
    preset = None  # [safeguards] preset: its own values, and every law's (Law.safeguard_preset)
    for section, cls in SETUP_SECTIONS.items():
        values = data.get(section, {})
        if not isinstance(values, dict):
            raise ConfigError(section, f"must be a table ([{section}]), got {excerpt(values)}", loc.where(section))
        values = dict(values)
        start = getattr(base.setup, section)
        if section == "safeguards" and "preset" in values:
            preset = values.pop("preset")
            if not isinstance(preset, str) or preset not in SAFEGUARD_PRESETS:
                raise ConfigError("safeguards.preset", f"unknown value {excerpt(preset)}{_hint(str(preset), SAFEGUARD_PRESETS)}; "
                                  f"allowed: {list(SAFEGUARD_PRESETS)}", loc.where("safeguards", "preset"))
            start = SAFEGUARD_PRESETS[preset]
        if section in SECTION_SWITCHES and section in data:
            key, on = SECTION_SWITCHES[section]
            values.setdefault(key, on)  # a section given in the file switches its model on
        nested = {}
        for key, sub in list(values.items()):  # a table inside the section, e.g. [targets.deploy]
            f = next((x for x in dataclasses.fields(cls) if x.name == key), None)
            if f is not None and dataclasses.is_dataclass(getattr(start, key)):
                if not isinstance(sub, dict):
                    raise ConfigError(f"{section}.{key}", f"must be a table ([{section}.{key}]), got {excerpt(sub)}",
                                      loc.where(f"{section}.{key}"))
                nested[key] = build_dataclass(type(getattr(start, key)), values.pop(key), f"{section}.{key}",
                                              getattr(start, key), loc)
        parts[section] = dataclasses.replace(build_dataclass(cls, values, section, start, loc), **nested)
    return parts, preset


def _law_sections(data: dict, base: Config, preset: str | None, loc) -> dict:
    """Every law's parameter section of ``data`` over ``base``'s (after the safeguard ``preset``'s values, if any):
    {the law's attribute of LawParameters: its parameters}."""
    law_parts = {}
    for section, cls in LAW_SECTIONS.items():
        values = data.get(section, {})
        if not isinstance(values, dict):
            raise ConfigError(section, f"must be a table ([{section}]), got {values!r}", loc.where(section))
        spec_ = law_registry.get(section)
        start = getattr(base.setup.laws, spec_.attribute)
        if preset is not None:
            start = dataclasses.replace(start, **spec_.preset(preset))
        law_parts[spec_.attribute] = build_dataclass(cls, values, section, start, loc)
    return law_parts


def _dispersions_and_sensors(data: dict, base: Config, loc) -> tuple[dict, Sensors]:
    """([dispersions.*] and [sensors.*] tables over ``base``'s dispersions, each checked; the [sensors] values)."""
    dispersions = dict(base.dispersions)
    raw = data.get("dispersions", {})
    if not isinstance(raw, dict):
        raise ConfigError("dispersions", "must be a table", loc.where("dispersions"))
    sensors_raw = data.get("sensors", {})
    if not isinstance(sensors_raw, dict):
        raise ConfigError("sensors", f"must be a table ([sensors]), got {excerpt(sensors_raw)}", loc.where("sensors"))
    sensor_tables = {k: v for k, v in sensors_raw.items() if isinstance(v, dict)}
    sensors = build_dataclass(Sensors, {k: v for k, v in sensors_raw.items() if not isinstance(v, dict)}, "sensors",
                              base.sensors, loc)
    for section, tables in (("dispersions", raw), ("sensors", sensor_tables)):
        allowed = [d.name for d in DISPERSED if d.section == section]
        for name, values in tables.items():
            table = f"{section}.{name}"
            if table not in DISPERSED_BY_TABLE:
                what = "dispersion" if section == "dispersions" else "sensor error"
                raise ConfigError(table, f"unknown {what}{_hint(name, allowed)}; allowed: {allowed}", loc.where(table))
            # a dispersion given in the file replaces the default one whole
            if not isinstance(values, dict):
                raise ConfigError(table, f"must be a table, got {excerpt(values)}", loc.where(table))
            spec_ = DISPERSED_BY_TABLE[table]
            cls = DISPERSION_CLASSES[spec_.unit]
            d = build_dataclass(cls, values, table, cls(), loc)
            validate_dispersion(spec_, d, loc.where(table))
            dispersions[name] = d
    return dispersions, sensors


def _atmosphere(data: dict, base: Config, setup, source: str, loc, dispersions: dict) -> AtmospherePerturbation:
    """[atmosphere.perturbation] over ``base``'s, its profiles file read and checked."""
    atmosphere = base.atmosphere
    atm_raw = data.get("atmosphere", {})
    if not isinstance(atm_raw, dict):
        raise ConfigError("atmosphere", f"must be a table, got {excerpt(atm_raw)}", loc.where("atmosphere"))
    for key in atm_raw:
        if key != "perturbation":
            raise ConfigError(f"atmosphere.{key}", f"unknown key{_hint(key, ['perturbation'])}; allowed: ['perturbation']",
                              loc.where("atmosphere", key))
    if "perturbation" in atm_raw:
        values = atm_raw["perturbation"]
        if not isinstance(values, dict):
            raise ConfigError("atmosphere.perturbation", f"must be a table, got {excerpt(values)}",
                              loc.where("atmosphere.perturbation"))
        atmosphere = build_dataclass(AtmospherePerturbation, values, "atmosphere.perturbation", base.atmosphere, loc)
        atmosphere = _resolve_profiles(atmosphere, setup, source, loc, dispersions)
    return atmosphere


def _check_combinations(setup, dispersions: dict, sensors: Sensors, loc) -> None:
    """What the sections allow one by one and not together: a constant navigation error with navigation on, white
    noise with a continuous law."""
    offsets = [name for name in ("altitude", "speed", "flight_path") if name in dispersions]
    if setup.navigation.enabled and offsets:
        raise ConfigError(f"sensors.{offsets[0]}", "a constant navigation error cannot be combined with [navigation] "
                          "enabled = true (the dead-reckoned state carries the navigation errors); remove one",
                          loc.where(f"sensors.{offsets[0]}"))
    noisy = sensors.drag_noise_ms2 > 0.0 or sensors.lift_noise_ms2 > 0.0
    if noisy and setup.guidance.cycle_s <= 0.0:
        raise ConfigError("sensors.drag_noise_ms2/lift_noise_ms2", "white noise needs a sampled law: set "
                          "[guidance] cycle_s > 0 (a continuous law would see a new noise value at every RK4 stage)",
                          loc.where("sensors"))


def _resolve_profiles(atmosphere: AtmospherePerturbation, setup, source: str, loc, dispersions=None
                      ) -> AtmospherePerturbation:
    """A profiles file is named relative to its config file; it is read, validated and its bytes' SHA-256 recorded."""
    if atmosphere.model != "profiles":
        return atmosphere
    if not atmosphere.file:
        raise ConfigError("atmosphere.perturbation.file", "model = \"profiles\" needs a file of density-ratio "
                          "profiles (CSV or parquet: altitude_km and one column per profile)",
                          loc.where("atmosphere.perturbation"))
    path = Path(atmosphere.file).expanduser()
    if not path.is_absolute() and source and Path(source).exists():
        path = Path(source).resolve().parent / path

    where = loc.where("atmosphere.perturbation", "file")
    profiles = read_profiles(str(path), where=where)  # validates, or ConfigError
    digest = file_sha256(str(path))
    if atmosphere.file_sha256 and atmosphere.file_sha256 != digest:
        raise ConfigError("atmosphere.perturbation.file_sha256", f"{str(path)[:200]} has changed since it was "
                          f"recorded (SHA-256 {digest[:12]}..., recorded {str(atmosphere.file_sha256)[:12]}...); "
                          "restore the file, or start a new campaign", where)
    entry = (dispersions or {}).get("entry_altitude")
    top_offset_km = 0.0
    if entry is not None:  # the highest entry altitude the draws can give
        top_offset_km = entry.mean_km + 5.0 * entry.sigma_km if entry.distribution == "normal" else entry.high_km
    check_profile_coverage(profiles, setup, where, max(top_offset_km, 0.0))
    return dataclasses.replace(atmosphere, file=str(path), file_sha256=digest)


def merged_tables(base: dict, extra: dict) -> dict:
    """``base`` (a parsed TOML configuration) with ``extra``'s keys set over it, tables merged key by key (a
    value of ``extra`` replaces base's): an overlay of a configuration file, before it is validated."""
    out = dict(base)
    for key, value in extra.items():
        both = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = merged_tables(out[key], value) if both else value
    return out


def load_config(path: str | Path | None = None, check_runs: bool = True, overlay: dict | None = None) -> Config:
    """Load and validate a TOML configuration; ``None`` gives the built-in defaults (``check_runs``: see
    :func:`config_from_dict`); ``overlay``: keys set over the file's before it is validated
    (:func:`merged_tables`; its relative file names still resolve against the file's folder)."""
    if path is None and not overlay:
        return Config()
    if path is None:
        return config_from_dict(overlay, "built-in defaults with an overlay", None, check_runs)
    p = Path(path)
    text = read_config_text(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("‹config›", f"{p} is not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError("‹config›", f"{p} nests tables or arrays too deeply for a configuration") from None
    if overlay:  # the file's line numbers no longer locate every key
        return config_from_dict(merged_tables(data, overlay), str(p), None, check_runs)
    return config_from_dict(data, str(p), text, check_runs)


def read_config_text(p: Path) -> str:
    """The text of a config file: a regular UTF-8 file of at most MAX_CONFIG_BYTES, read without blocking."""
    try:  # O_NONBLOCK: opening a FIFO does not wait for a writer
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ConfigError("‹config›", f"cannot read {p}: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
                    "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
            raise ConfigError("‹config›", f"{p} is {kind}; a configuration is a TOML text file")
        chunks, size = [], 0
        while size <= MAX_CONFIG_BYTES:
            chunk = os.read(fd, MAX_CONFIG_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise ConfigError("‹config›", f"cannot read {p}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > MAX_CONFIG_BYTES:
        raise ConfigError("‹config›", f"{p} is larger than {MAX_CONFIG_BYTES >> 10} KiB; a configuration is a few kB of TOML")
    data = b"".join(chunks)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError("‹config›", f"{p}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x}); "
                          "a configuration is a TOML text file in UTF-8") from None
    if "\0" in text:
        raise ConfigError("‹config›", f"{p} is a binary file; a configuration is a TOML text file")
    return text


def config_to_dict(config: Config) -> dict:
    """The resolved configuration as plain data (for manifests, reports, re-loading): every shared section, and the
    sections of the laws the campaign flies or whose parameters differ from their defaults (the others, left out,
    read back as their defaults)."""
    out = {section: dataclasses.asdict(getattr(config.setup, section)) for section in SETUP_SECTIONS}
    for section in LAW_SECTIONS:  # the flown laws' sections, and any other that differs from its defaults: a
        spec_ = law_registry.get(section)  # law installed later changes no stored plan (nor its fingerprint)
        params = getattr(config.setup.laws, spec_.attribute)
        if section in config.montecarlo.laws or params != spec_.parameters():
            out[section] = {k: v for k, v in dataclasses.asdict(params).items() if v is not None}  # None: derived
    mc = dataclasses.asdict(config.montecarlo)
    mc["laws"] = list(mc["laws"])
    out["montecarlo"] = mc
    out["dispersions"] = {}
    for name, d in config.dispersions.items():
        section = next(s.section for s in DISPERSED if s.name == name)
        out.setdefault(section, {})[name] = dataclasses.asdict(d)
    sensors = dataclasses.asdict(config.sensors)
    if any(sensors.values()):
        out.setdefault("sensors", {}).update(sensors)
    if config.atmosphere.model != "none":
        out["atmosphere"] = {"perturbation": dataclasses.asdict(config.atmosphere)}
    return out


def as_config(config, check_runs: bool = True) -> Config:
    """A Config from a TOML path, a Config, or None (the built-in defaults); ``check_runs=False`` when a run count
    given beside it replaces the file's (the plan checks the design with that count)."""
    if isinstance(config, Config):
        return config
    if config is None or isinstance(config, (str, os.PathLike)):
        return load_config(config, check_runs=check_runs)
    raise ConfigError("‹config›", f"must be a TOML file path or an entryguide Config, got {type(config).__name__}")


def check_factors(mass, density, cl, cd) -> Factors:
    """Dispersion factors of the plant (None: 1), each checked against its allowed range (its option named)."""
    fields = {f.name: f for f in dataclasses.fields(Factors)}
    values = {}
    for name, value in (("mass", mass), ("density", density), ("cl", cl), ("cd", cd)):
        values[name] = 1.0 if value is None else check_value(option(f"{name}_factor"), value, fields[name])
    return Factors(**values)
