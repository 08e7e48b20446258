"""Equal tuning: laws' gains searched the same way before they are compared.

A comparison of two laws at gains that one side chose says little about the laws.  So each law that
declares tuning knobs (``Law.tuning``: how a bandwidth multiplier m and a second multiplier r set its
gains, and where its drag-error poles fall) gets the same small grid search, on *tuning draws* apart
from the evaluation draws (the campaign's seed + 1, at most :data:`TUNING_RUNS` runs), with one
objective, :data:`OBJECTIVE_TEXT`; the tuned gains are then flown on the campaign's draws as variants
(``variants/tuning.parquet``, the search in ``variants/tuning.json``).  Which laws are tuned and how
the result is judged is a study's choice (e.g. :mod:`entryguide.studies.yan2019.tuning`).

* m, the bandwidth multiplier, scales every drag-error pole of the law;
* r, the second multiplier, scales the law's second gain (``Law.tuning.second_name``).

A grid point is infeasible, and not flown, when the set-up fails
:func:`entryguide.config.validate_setup` (ranges, Hurwitz matrices, RK4 stability of the law's modes)
or a drag-error pole is too fast for the RK4 step (|lambda| step > RK4_STABLE); it is infeasible after
flying when it loses a run.

Why these grids: gains act multiplicatively, so the steps are geometric, and the default gains
(m = r = 1) are a grid point, so the objective at the default is measured on the same tuning draws.
The default grid, 7 x 5 points per law, m = 1.5^-2..1.5^4 and r = 2^-2..2^2: from a loop 2.25 times
slower than the default to one 5 times faster (for the paper's laws the drag-error natural frequency
then stays below the campaign observer's poles: a high-gain observer must be the faster loop), the
second gain from a quarter to four times its default.  Every law gets the same 35 points: the same
search budget.  :data:`GRIDS` ``"large"`` (17 x 13 per law: half the steps, m up to 7.6, r from 1/8
to 8) takes a minute or two.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.config import RK4_STABLE, build_dataclass, validate_setup
from entryguide.errors import ConfigError
from entryguide.model import Config, Setup
from entryguide.stats import fmt
from entryguide.variants import Variant, fly_variant_nominals, fly_variants, load_variants, store_variants

TUNING = "tuning"  #: variants/tuning.parquet (the tuned gains on the campaign's draws) and variants/tuning.json
TUNING_RUNS = 200  #: runs of the tuning draws (at most the campaign's own)
OBJECTIVE = "p95_abs_downrange_error_km"
OBJECTIVE_TEXT = ("the 95th percentile of |downrange error| over the tuning draws, a candidate that loses a run "
                  "(status not `ok`) being infeasible")


@dataclass(frozen=True)
class Grid:
    """Multipliers of the default gains searched for every tuned law."""

    bandwidth: tuple  #: m, multipliers of every drag-error pole
    second: tuple  #: r, multipliers of each law's second gain (Law.tuning.second_name)

    def describe(self) -> str:
        return (f"bandwidth x m for m in {{{', '.join(f'{m:.3g}' for m in self.bandwidth)}}}, second gain x r for r "
                f"in {{{', '.join(f'{r:.3g}' for r in self.second)}}}")


GRIDS = {
    "default": Grid(tuple(1.5**j for j in range(-2, 5)), tuple(2.0**j for j in range(-2, 3))),
    "large": Grid(tuple(1.5 ** (j / 2) for j in range(-6, 11)), tuple(2.0 ** (j / 2) for j in range(-6, 7))),
}


@dataclass(frozen=True)
class Candidate:
    """One grid point of one law: its gains and, once scored, its objective on the tuning draws."""

    law: str
    bandwidth_factor: float  #: m
    second_factor: float  #: r
    params: dict  #: the law's parameters set (config units)
    reason: str = ""  #: why it is infeasible before flying ("" if it can be flown)
    objective_km: float = math.nan  #: the objective over the runs with status ok, km
    n_lost: int = 0  #: tuning runs that did not end ok
    runs: int = 0  #: tuning runs flown

    @property
    def flown(self) -> bool:
        return self.runs > 0

    @property
    def feasible(self) -> bool:
        """Flown, every run ok, a finite objective."""
        return self.flown and not self.reason and self.n_lost == 0 and math.isfinite(self.objective_km)

    @property
    def is_default(self) -> bool:
        return self.bandwidth_factor == 1.0 and self.second_factor == 1.0

    def variant(self, key: str, name: str) -> Variant:
        return Variant(key, name, self.law, {self.law: dict(self.params)})

    def describe(self) -> str:
        return describe_gains(self.law, self.params)


def knobs(law: str):
    """The law's tuning knobs (``Law.tuning``); ConfigError for a law that declares none."""
    from entryguide.laws import get, tuned_laws, USER_LAWS

    spec = get(law)
    if spec.law.tuning is None:
        raise ConfigError("--law", f"no gains to tune for law {law!r}; tunable laws: {', '.join(tuned_laws(USER_LAWS))}")
    return spec.law.tuning


def describe_gains(law: str, params: dict) -> str:
    """The law's gains ``params`` as text."""
    return knobs(law).describe(params)


def gains(law: str, setup: Setup, m: float, r: float) -> dict:
    """The parameters of ``law`` at grid point (m, r) around the gains of ``setup`` (config units)."""
    from entryguide.laws import get

    return knobs(law).gains(get(law).resolved(setup), m, r)


def drag_error_poles(law: str, setup: Setup) -> np.ndarray:
    """Poles of the ideal drag-error dynamics the law's gains place in ``setup`` (1/s; ``Law.tuning.poles``)."""
    from entryguide.laws import get

    return np.asarray(knobs(law).poles(get(law).resolved(setup)))


def _others_pinned(base: Setup, law: str) -> Setup:
    """``base`` with every other law's derived parameters fixed at their values (a law whose defaults derive from
    eps0, like HGOGL's, is not moved by a candidate of the paper's law, nor judged with it)."""
    from entryguide.laws import REGISTRY

    setup = base
    for name, spec in REGISTRY.items():
        if name != law and spec.configurable:
            setup = setup.with_law(name, **spec.resolved(base))
    return setup


def infeasible_reason(law: str, base: Setup, params: dict) -> str:
    """Why ``law`` cannot fly ``params`` on ``base`` ("" if it can): ranges, validate_setup (the other laws' derived
    parameters held), RK4 of its drag-error poles."""
    from entryguide.laws import get

    spec = get(law)
    try:
        build_dataclass(spec.parameters, params, law, getattr(base.laws, spec.attribute))
        setup = _others_pinned(base, law).with_law(law, **params)
        validate_setup(setup)
    except ConfigError as exc:
        return str(exc)
    fastest = float(np.max(np.abs(drag_error_poles(law, setup))))
    if fastest * setup.numerics.step_s > RK4_STABLE:
        return (f"drag-error pole {fastest:.3g} 1/s too fast for step_s = {setup.numerics.step_s:g} s "
                f"(|lambda| step > {RK4_STABLE})")
    return ""


def candidates(law: str, base: Setup, grid: Grid) -> list[Candidate]:
    """The grid points of ``law`` (m outer, r inner), each checked before anything flies."""
    out = []
    for m in grid.bandwidth:
        for r in grid.second:
            params = gains(law, base, m, r)
            out.append(Candidate(law, float(m), float(r), params, infeasible_reason(law, base, params)))
    return out


def objective(rows: pd.DataFrame) -> tuple[float, int]:
    """(95th percentile of |downrange error| over the runs with status ok (km), runs not ok)."""
    ok = rows["status"].to_numpy() == "ok"
    dr = np.abs(rows["downrange_error_km"].to_numpy()[ok])
    return (float(np.percentile(dr, 95)) if len(dr) else math.nan), int(np.sum(~ok))


def choose(scored: list[Candidate]) -> Candidate | None:
    """The feasible candidate with the smallest objective (the first in grid order on a tie), or None."""
    best = None
    for c in scored:
        if c.feasible and (best is None or c.objective_km < best.objective_km):
            best = c
    return best


def search(cands: list[Candidate], score) -> list[Candidate]:
    """Score the candidates that can fly: ``score(list)`` returns one (objective, runs lost, runs) per candidate."""
    todo = [i for i, c in enumerate(cands) if not c.reason]
    results = dict(zip(todo, score([cands[i] for i in todo]))) if todo else {}
    out = list(cands)
    for i, (value, lost, runs) in results.items():
        out[i] = dataclasses.replace(cands[i], objective_km=value, n_lost=lost, runs=runs)
    return out


def flying_score(base: Setup, reference, draws: pd.DataFrame, factors, workers: int = 1):
    """A score for :func:`search`: every candidate flown on the tuning draws (one batch, ``workers`` processes)."""

    def score(cands: list[Candidate]) -> list[tuple[float, int, int]]:
        variants = [c.variant(f"c{i}", f"candidate {i}") for i, c in enumerate(cands)]
        flown = fly_variants(variants, base, reference, draws, factors, workers)
        out = []
        for v in variants:
            rows = flown[flown["variant"] == v.key]
            out.append((*objective(rows), len(rows)))
        return out

    return score


# ------------------------------------------------------------ the procedure --

@dataclass(frozen=True)
class TuningResult:
    """A finished search: where the tuning draws came from, the grid and every candidate scored."""

    runs: int
    seed: int
    sampling: str
    evaluation_seed: int
    grid_name: str
    grid: Grid
    candidates: tuple

    def of(self, law: str) -> list[Candidate]:
        return [c for c in self.candidates if c.law == law]

    def chosen(self, law: str) -> Candidate | None:
        return choose(self.of(law))

    def default(self, law: str) -> Candidate:
        return next(c for c in self.of(law) if c.is_default)

    def on_edge(self, law: str) -> list[str]:
        """Where the chosen point sits on the edge of the grid ("bandwidth", "damping ratio" or "gain k")."""
        c = self.chosen(law)
        if c is None:
            return []
        edges = []
        if c.bandwidth_factor in (min(self.grid.bandwidth), max(self.grid.bandwidth)):
            edges.append("bandwidth")
        if c.second_factor in (min(self.grid.second), max(self.grid.second)):
            edges.append(knobs(law).second_name)
        return edges

    @property
    def laws(self) -> list[str]:
        return list(dict.fromkeys(c.law for c in self.candidates))

    def to_dict(self) -> dict:
        return {"runs": self.runs, "seed": self.seed, "sampling": self.sampling,
                "evaluation_seed": self.evaluation_seed, "grid_name": self.grid_name,
                "grid": dataclasses.asdict(self.grid), "objective": OBJECTIVE,
                "candidates": [dataclasses.asdict(c) for c in self.candidates]}

    @staticmethod
    def from_dict(d: dict) -> "TuningResult":
        grid = Grid(tuple(d["grid"]["bandwidth"]), tuple(d["grid"]["second"]))
        cands = tuple(Candidate(**{**c, "objective_km": math.nan if c["objective_km"] is None else c["objective_km"]})
                      for c in d["candidates"])
        return TuningResult(d["runs"], d["seed"], d["sampling"], d["evaluation_seed"], d["grid_name"], grid, cands)


def tuning_config(config: Config, runs: int | None = None, seed: int | None = None) -> Config:
    """The tuning draws' configuration: ``config`` with ``runs`` (default: min(200, the campaign's)) and ``seed``
    (default: the campaign's + 1); a Saltelli design becomes random sampling.  The seed must differ from the
    campaign's: never tune on the evaluation draws."""
    from entryguide.campaign import plan_with

    mc = config.montecarlo
    runs = min(TUNING_RUNS, mc.runs) if runs is None else runs
    if seed is None:
        seed = mc.seed + 1 if mc.seed < 2**63 - 1 else mc.seed - 1
    if seed == mc.seed:
        raise ConfigError("--seed", f"the tuning seed must differ from the evaluation seed {mc.seed} "
                          "(never tune on the evaluation draws)")
    if mc.sampling == "saltelli":  # a design for Sobol indices, not for tuning
        config = dataclasses.replace(config, montecarlo=dataclasses.replace(mc, sampling="random"))
    return plan_with(config, runs, seed).config


def tune(config: Config, laws, runs: int | None = None, seed: int | None = None, grid: str = "default",
         workers: int = 1) -> TuningResult:
    """Search every law's grid on the tuning draws of ``config`` (the evaluation campaign); nothing of the
    evaluation draws is used.  The same for any number of ``workers``."""
    from entryguide.campaign import campaign_inputs

    if grid not in GRIDS:
        raise ConfigError("--grid", f"unknown grid {grid!r}; allowed: {', '.join(GRIDS)}")
    tcfg = tuning_config(config, runs, seed)
    base, reference, draws, factors = campaign_inputs(tcfg)
    cands = [c for law in laws for c in candidates(law, base, GRIDS[grid])]
    scored = search(cands, flying_score(base, reference, draws, factors, workers))
    mc = tcfg.montecarlo
    return TuningResult(mc.runs, mc.seed, mc.sampling, config.montecarlo.seed, grid, GRIDS[grid], tuple(scored))


def tuned_variants(result: TuningResult) -> list[Variant]:
    """The chosen gains of each law, as variants (laws without a feasible candidate are left out)."""
    from entryguide.laws import label

    out = []
    for law in result.laws:
        c = result.chosen(law)
        if c is not None:
            out.append(c.variant(f"tuned_{law}", f"{label(law)}, tuned gains ({c.describe()})"))
    return out


def default_variants(laws) -> list[Variant]:
    """Each law at the configured gains (what the campaign itself flies)."""
    from entryguide.laws import label

    return [Variant(f"default_{law}", f"{label(law)}, default gains", law) for law in laws]


def fly_on_campaign(config: Config, variants: list[Variant], workers: int = 1):
    """(rows, nominal terminal values) of ``variants`` on the campaign's own (evaluation) draws."""
    from entryguide.variants import variant_inputs

    setup, reference, draws, factors = variant_inputs(config)
    return fly_variants(variants, setup, reference, draws, factors, workers), \
        fly_variant_nominals(variants, config.setup, reference)


def store_tuning(folder: Path, config: Config, fingerprint: str, laws, workers: int = 1, echo=None) -> TuningResult:
    """Tune ``laws`` on the tuning draws, fly the tuned gains on the campaign's draws, store both in
    folder/variants/ (``tuning.json``: the search; ``tuning.parquet``: the flown rows)."""
    from entryguide.io import write_json
    from entryguide.variants import variants_path

    result = tune(config, laws, workers=workers)
    if echo is not None:
        echo(search_text(result))
    variants = tuned_variants(result)
    flown, nominal = fly_on_campaign(config, variants, workers)
    write_json({"fingerprint": fingerprint, **result.to_dict()}, variants_path(folder, TUNING).with_suffix(".json"))
    store_variants(folder, flown, variants, nominal, fingerprint, TUNING)
    return result


def load_tuning(folder: Path):
    """(search, flown rows, variants, nominal, fingerprint) stored by :func:`store_tuning`, or None."""
    from entryguide.io import read_json
    from entryguide.variants import variants_path

    path = variants_path(folder, TUNING).with_suffix(".json")
    stored = load_variants(folder, TUNING)
    if stored is None or not path.exists():
        return None
    record = read_json(path)
    return (TuningResult.from_dict(record), *stored)


def candidate_table(result: TuningResult, law: str) -> list[list[str]]:
    """The objective of every candidate of ``law`` (km), rows m, columns r; "lost n" or "rejected" otherwise."""
    grid = result.grid
    by = {(c.bandwidth_factor, c.second_factor): c for c in result.of(law)}
    chosen = result.chosen(law)
    rows = [[f"{law}: bandwidth m (rows), {knobs(law).second_name} r (columns)"] + [f"r = {r:.3g}" for r in grid.second]]
    for m in grid.bandwidth:
        row = [f"m = {m:.3g}"]
        for r in grid.second:
            c = by[(float(m), float(r))]
            if c.reason:
                cell = "rejected"
            elif c.n_lost:
                cell = f"lost {c.n_lost}"
            else:
                cell = fmt(c.objective_km, 2)
            tags = [t for t, yes in (("tuned", c is chosen), ("default", c.is_default)) if yes]
            row.append(cell + (f" ({', '.join(tags)})" if tags else ""))
        rows.append(row)
    return rows


def gains_rows(result: TuningResult, nominal: dict | None = None) -> list[list[str]]:
    """Per law: default and tuned gains, the grid point, the objective on the tuning draws at both."""
    head = ["Law", "gains searched", "default gains", "tuned gains", "grid point", "objective at default gains (km)",
            "objective at tuned gains (km)", "candidates feasible / searched"]
    if nominal is not None:
        head.append("nominal downrange error at tuned gains (m)")
    rows = [head]
    for law in result.laws:
        d, c = result.default(law), result.chosen(law)
        cands = result.of(law)
        edge = result.on_edge(law)
        point = "-" if c is None else (f"m = {c.bandwidth_factor:.3g}, r = {c.second_factor:.3g}"
                                       + (f" (edge of the grid in {' and '.join(edge)})" if edge else ""))
        row = [law, knobs(law).text, d.describe(), "none feasible" if c is None else c.describe(), point,
               fmt(d.objective_km, 2) + ("" if d.feasible else f" ({d.n_lost} runs lost)"),
               "-" if c is None else fmt(c.objective_km, 2), f"{sum(x.feasible for x in cands)} / {len(cands)}"]
        if nominal is not None:
            nom = nominal.get(f"tuned_{law}")
            row.append("-" if nom is None else (fmt(nom["downrange_error_km"] * 1e3, 1) if nom["status"] == "ok"
                                                else nom["status"]))
        rows.append(row)
    return rows


def search_text(result: TuningResult) -> str:
    """One line per law: the tuned gains and the objective (for the terminal)."""
    lines = [f"equal tuning on {result.runs} draws of seed {result.seed} ({result.grid_name} grid, objective "
             f"{OBJECTIVE}):"]
    for law in result.laws:
        c, d = result.chosen(law), result.default(law)
        tuned = "no feasible candidate" if c is None else f"{c.describe()} ({c.objective_km:.2f} km)"
        lines.append(f"  {law}: default {d.describe()} ({d.objective_km:.2f} km) -> tuned {tuned}")
    return "\n".join(lines)
