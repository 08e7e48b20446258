"""Equal tuning: laws' gains searched the same way before they are compared.

A comparison of two laws at gains that one side chose says little about the laws.  So each law that
declares tuning knobs (``Law.tuning``: how a bandwidth multiplier m and a second multiplier r set its
gains, and where its drag-error poles fall) gets the same small grid search, on *tuning draws* apart
from the evaluation draws (the campaign's seed + 1, at most :data:`TUNING_RUNS` runs), with one
objective, :data:`OBJECTIVE_TEXT`, in the loop the campaign flies (its guidance cycle, actuator and
reversals: the tuning draws fly the campaign's own set-up); the tuned gains are then flown on the
campaign's draws as variants (``variants/tuning.parquet``, the search in ``variants/tuning.json``).
:func:`entryguide.comparison.extras.fly_extras` tunes every flown law that declares knobs whenever a campaign flies
at least two of them (and, for a flight-like loop, tunes them again in the paper's ideal loop:
``variants/tuning_ideal_loop.*``); how a result is judged is a study's choice (e.g.
:mod:`entryguide.studies.yan2019.tuning`).

* m, the bandwidth multiplier, scales every drag-error pole of the law;
* r, the second multiplier, scales the law's second gain (``Law.tuning.second_name``);
* q, the observer multiplier, scales the campaign's observer epsilon (``[montecarlo] observer_gain_eps``)
  for a law with a high-gain observer that reads the shared ``[observer]`` section (``Law.observer`` and
  ``"observer"`` in ``Law.uses``).  It is searched after m and r, at the chosen (m, r) only: a 1-D
  refinement over :attr:`Grid.observer` (q = 1 is the chosen point itself, already flown), so every law
  with such an observer gets the same 3 candidates more.  A law whose observer has its own gains (a
  parameter of its section) searches them with m and r instead.

A grid point is infeasible, and not flown, when the set-up fails
:func:`entryguide.config.parse.validate_setup` (ranges, Hurwitz matrices, RK4 stability of the law's modes)
or a drag-error pole is too fast for the RK4 step (|lambda| step > RK4_STABLE); it is infeasible after
flying when it loses a run.

Why these grids: gains act multiplicatively, so the steps are geometric, and the default gains
(m = r = 1) are a grid point, so the objective at the default is measured on the same tuning draws.
The default grid, 7 x 5 points per law, m = 1.5^-2..1.5^4 and r = 2^-2..2^2: from a loop 2.25 times
slower than the default to one 5 times faster (for the paper's laws the drag-error natural frequency
then stays below the campaign observer's poles: a high-gain observer must be the faster loop), the
second gain from a quarter to four times its default.  Every law gets the same 35 points: the same
search budget (and 3 more for the observer epsilon, q in {1/2, 2, 4}: from an observer twice as fast to
one four times slower; a high-gain observer only needs to be faster than the loop it serves, and a
slower one filters more of what the sampled loop and the actuator add).  :data:`GRIDS` ``"large"``
(17 x 13 per law: half the steps, m up to 7.6, r from 1/8 to 8; q in {1/4, 1/2, 1, 2, 4, 8}) takes a
minute or two.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.analysis.stats import fmt
from entryguide.campaign.plan import campaign_inputs, plan_with
from entryguide.comparison.variants import (
    Variant,
    apply_changes,
    fly_variant_nominals,
    fly_variants,
    load_variants,
    store_variants,
    variant_inputs,
    variants_path,
)
from entryguide.config.model import Config, Setup
from entryguide.config.parse import RK4_STABLE, build_dataclass, validate_setup
from entryguide.errors import ConfigError
from entryguide.io import read_json, write_json
from entryguide.plugin.registry import REGISTRY, USER_LAWS, get, label, tuned_laws

TUNING = "tuning"  #: variants/tuning.parquet (the tuned gains on the campaign's draws) and variants/tuning.json
#: variants/tuning_ideal_loop.*: the same laws tuned in the paper's ideal loop (a flight-like campaign's realism cost)
TUNING_IDEAL_LOOP = "tuning_ideal_loop"
TUNING_RUNS = 200  #: runs of the tuning draws (at most the campaign's own)
OBJECTIVE = "p95_abs_downrange_error_km"
OBJECTIVE_TEXT = ("the 95th percentile of |downrange error| over the tuning draws, a candidate that loses a run "
                  "(status not `ok`) being infeasible")


@dataclass(frozen=True)
class Grid:
    """Multipliers of the default gains searched for every tuned law."""

    bandwidth: tuple  #: m, multipliers of every drag-error pole
    second: tuple  #: r, multipliers of each law's second gain (Law.tuning.second_name)
    observer: tuple = (1.0,)  #: q, multipliers of the campaign's observer epsilon, searched at the chosen (m, r)

    def describe(self) -> str:
        text = (f"bandwidth x m for m in {{{', '.join(f'{m:.3g}' for m in self.bandwidth)}}}, second gain x r for r "
                f"in {{{', '.join(f'{r:.3g}' for r in self.second)}}}")
        if self.refined:
            text += (f"; then, at the chosen (m, r) of a law with the shared high-gain observer, the campaign's "
                     f"observer epsilon x q for q in {{{', '.join(f'{q:.3g}' for q in self.observer)}}}")
        return text

    @property
    def refined(self) -> tuple:
        """The observer multipliers flown in the refinement (q = 1 is the chosen grid point itself)."""
        return tuple(q for q in self.observer if q != 1.0)


GRIDS = {
    "default": Grid(tuple(1.5**j for j in range(-2, 5)), tuple(2.0**j for j in range(-2, 3)), (0.5, 1.0, 2.0, 4.0)),
    "large": Grid(tuple(1.5 ** (j / 2) for j in range(-6, 11)), tuple(2.0 ** (j / 2) for j in range(-6, 7)),
                  tuple(2.0**j for j in range(-2, 4))),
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
    observer_factor: float = 1.0  #: q (1: the campaign's observer epsilon)
    observer_eps_s: float | None = None  #: the observer epsilon it flies, s (None: the campaign's)

    @property
    def flown(self) -> bool:
        return self.runs > 0

    @property
    def feasible(self) -> bool:
        """Flown, every run ok, a finite objective."""
        return self.flown and not self.reason and self.n_lost == 0 and math.isfinite(self.objective_km)

    @property
    def is_default(self) -> bool:
        return self.bandwidth_factor == 1.0 and self.second_factor == 1.0 and self.observer_factor == 1.0

    @property
    def on_grid(self) -> bool:
        """A point of the (m, r) grid (not of the observer refinement)."""
        return self.observer_factor == 1.0

    def changes(self, observer_eps_s: float | None = None) -> dict:
        """The set-up changes this candidate flies ({section: {field: value}}): its law's gains and, when refined,
        the observer epsilon (``observer_eps_s``: the epsilon its q multiplies instead, e.g. the single-case one
        for a nominal flight)."""
        out = {self.law: dict(self.params)}
        if self.observer_eps_s is not None:
            eps = self.observer_eps_s if observer_eps_s is None else self.observer_factor * observer_eps_s
            out["observer"] = {"observer_gain_eps": eps}
        return out

    def variant(self, key: str, name: str, loop: dict | None = None) -> Variant:
        """The candidate as a variant (``loop``: changes of the loop it was tuned in, e.g. the ideal loop's)."""
        return Variant(key, name, self.law, {**(loop or {}), **self.changes()})

    def describe(self) -> str:
        text = describe_gains(self.law, self.params)
        if self.observer_eps_s is not None:
            text += f", observer eps {self.observer_eps_s:.4g} s"
        return text


def knobs(law: str):
    """The law's tuning knobs (``Law.tuning``); ConfigError for a law that declares none."""
    spec = get(law)
    if spec.law.tuning is None:
        raise ConfigError("‹law›", f"no gains to tune for law {law!r}; tunable laws: {', '.join(tuned_laws(USER_LAWS))}")
    return spec.law.tuning


def describe_gains(law: str, params: dict) -> str:
    """The law's gains ``params`` as text."""
    return knobs(law).describe(params)


def gains(law: str, setup: Setup, m: float, r: float) -> dict:
    """The parameters of ``law`` at grid point (m, r) around the gains of ``setup`` (config units)."""
    return knobs(law).gains(get(law).resolved(setup), m, r)


def drag_error_poles(law: str, setup: Setup) -> np.ndarray:
    """Poles of the ideal drag-error dynamics the law's gains place in ``setup`` (1/s; ``Law.tuning.poles``)."""
    return np.asarray(knobs(law).poles(get(law).resolved(setup)))


def _others_pinned(base: Setup, law: str) -> Setup:
    """``base`` with every other law's derived parameters fixed at their values (a law whose defaults derive from
    eps0, like HGOGL's, is not moved by a candidate of the paper's law, nor judged with it)."""
    setup = base
    for name, spec in REGISTRY.items():
        if name != law and spec.configurable:
            setup = setup.with_law(name, **spec.resolved(base))
    return setup


def has_observer_knob(law: str) -> bool:
    """Whether the law's observer gain is the campaign's observer epsilon: a high-gain observer (``Law.observer``)
    reading the shared ``[observer]`` section (``Law.uses``)."""
    spec = get(law).law
    return spec.tuning is not None and spec.observer and "observer" in spec.uses


def infeasible_reason(law: str, base: Setup, params: dict, observer_eps_s: float | None = None) -> str:
    """Why ``law`` cannot fly ``params`` (and ``observer_eps_s``, if given) on ``base`` ("" if it can): ranges,
    validate_setup (the other laws' derived parameters held; RK4 of the observer), RK4 of its drag-error poles."""
    spec = get(law)
    try:
        build_dataclass(spec.parameters, params, law, getattr(base.laws, spec.attribute))
        setup = _others_pinned(base, law).with_law(law, **params)
        if observer_eps_s is not None:
            setup = dataclasses.replace(setup, observer=build_dataclass(
                type(setup.observer), {"observer_gain_eps": observer_eps_s}, "observer", setup.observer))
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


def refinements(chosen: Candidate, base: Setup, grid: Grid) -> list[Candidate]:
    """The observer refinement of a law's chosen grid point: the same gains (m, r) with the campaign's observer
    epsilon (``base``'s) times each q of ``grid.refined``, checked before flying; none for a law without the knob."""
    if chosen is None or not has_observer_knob(chosen.law):
        return []
    out = []
    for q in grid.refined:
        eps = float(q) * base.observer.observer_gain_eps
        out.append(dataclasses.replace(chosen, reason=infeasible_reason(chosen.law, base, chosen.params, eps),
                                       objective_km=math.nan, n_lost=0, runs=0, observer_factor=float(q),
                                       observer_eps_s=eps))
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


def search_laws(laws, base: Setup, grid: Grid, score) -> list[Candidate]:
    """The whole search of ``laws`` on ``base`` with ``score`` (see :func:`search`): every law's (m, r) grid in one
    batch, then one batch of the observer refinements at each law's chosen grid point (laws with the knob)."""
    scored = search([c for law in laws for c in candidates(law, base, grid)], score)
    refine = [c for law in laws for c in refinements(choose([x for x in scored if x.law == law]), base, grid)]
    return scored + search(refine, score)


def flying_score(base: Setup, reference, draws: pd.DataFrame, factors, workers: int = 1):
    """A score for :func:`search`: every candidate flown on the tuning draws (one batch, ``workers`` processes) on
    ``base``, the set-up of the loop it is tuned in."""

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
    loop: dict = dataclasses.field(default_factory=dict)  #: changes of the loop tuned in ({}: the campaign's own)

    def of(self, law: str) -> list[Candidate]:
        return [c for c in self.candidates if c.law == law]

    def chosen(self, law: str) -> Candidate | None:
        """The best candidate: the grid's best, or one of its observer refinements if that is better."""
        return choose(self.of(law))

    def chosen_on_grid(self, law: str) -> Candidate | None:
        """The best (m, r) grid point (q = 1), where the observer refinement was flown."""
        return choose([c for c in self.of(law) if c.on_grid])

    def refined(self, law: str) -> list[Candidate]:
        """The observer refinement of the law (q != 1), in grid order; [] without one."""
        return [c for c in self.of(law) if not c.on_grid]

    def default(self, law: str) -> Candidate:
        return next(c for c in self.of(law) if c.is_default)

    def on_edge(self, law: str) -> list[str]:
        """Where the chosen point sits on the edge of the grid ("bandwidth", "damping ratio" or "gain k", "observer
        epsilon")."""
        c = self.chosen(law)
        if c is None:
            return []
        edges = []
        if c.bandwidth_factor in (min(self.grid.bandwidth), max(self.grid.bandwidth)):
            edges.append("bandwidth")
        if c.second_factor in (min(self.grid.second), max(self.grid.second)):
            edges.append(knobs(law).second_name)
        if self.refined(law) and c.observer_factor in (min(self.grid.observer), max(self.grid.observer)):
            edges.append("observer epsilon")
        return edges

    @property
    def laws(self) -> list[str]:
        return list(dict.fromkeys(c.law for c in self.candidates))

    def to_dict(self) -> dict:
        return {"runs": self.runs, "seed": self.seed, "sampling": self.sampling,
                "evaluation_seed": self.evaluation_seed, "grid_name": self.grid_name,
                "grid": dataclasses.asdict(self.grid), "objective": OBJECTIVE, "loop": self.loop,
                "candidates": [dataclasses.asdict(c) for c in self.candidates]}

    @staticmethod
    def from_dict(d: dict) -> "TuningResult":
        grid = Grid(tuple(d["grid"]["bandwidth"]), tuple(d["grid"]["second"]), tuple(d["grid"].get("observer", (1.0,))))
        cands = tuple(Candidate(**{**c, "objective_km": math.nan if c["objective_km"] is None else c["objective_km"]})
                      for c in d["candidates"])
        return TuningResult(d["runs"], d["seed"], d["sampling"], d["evaluation_seed"], d["grid_name"], grid, cands,
                            d.get("loop") or {})


def tuning_config(config: Config, runs: int | None = None, seed: int | None = None) -> Config:
    """The tuning draws' configuration: ``config`` with ``runs`` (default: min(200, the campaign's)) and ``seed``
    (default: the campaign's + 1); a Saltelli design becomes random sampling.  The seed must differ from the
    campaign's: never tune on the evaluation draws."""
    mc = config.montecarlo
    runs = min(TUNING_RUNS, mc.runs) if runs is None else runs
    if seed is None:
        seed = mc.seed + 1 if mc.seed < 2**63 - 1 else mc.seed - 1
    if seed == mc.seed:
        raise ConfigError("‹seed›", f"the tuning seed must differ from the evaluation seed {mc.seed} "
                          "(never tune on the evaluation draws)")
    if mc.sampling == "saltelli":  # a design for Sobol indices, not for tuning
        config = dataclasses.replace(config, montecarlo=dataclasses.replace(mc, sampling="random"))
    return plan_with(config, runs, seed).config


def tune(config: Config, laws, runs: int | None = None, seed: int | None = None, grid: str | Grid = "default",
         workers: int = 1, loop: dict | None = None) -> TuningResult:
    """Search every law's grid on the tuning draws of ``config`` (the evaluation campaign), in the campaign's own
    loop (``loop``: changes to it, e.g. :func:`entryguide.comparison.extras.ideal_loop_changes`), then refine the observer
    epsilon at each law's chosen (m, r) where the law has that knob; nothing of the evaluation draws is used.
    ``grid``: a name of :data:`GRIDS` or a :class:`Grid`.  The same for any number of ``workers``."""
    if isinstance(grid, Grid):
        name, g = "custom", grid
    elif grid in GRIDS:
        name, g = grid, GRIDS[grid]
    else:
        raise ConfigError("‹grid›", f"unknown grid {grid!r}; allowed: {', '.join(GRIDS)}")
    tcfg = tuning_config(config, runs, seed)
    base, reference, draws, factors = campaign_inputs(tcfg)
    base = apply_changes(base, loop or {})
    scored = search_laws(laws, base, g, flying_score(base, reference, draws, factors, workers))
    mc = tcfg.montecarlo
    return TuningResult(mc.runs, mc.seed, mc.sampling, config.montecarlo.seed, name, g, tuple(scored), dict(loop or {}))


def tuned_variants(result: TuningResult) -> list[Variant]:
    """The chosen gains of each law, as variants flown in the loop they were tuned in (laws without a feasible
    candidate are left out)."""
    where = ", tuned in the ideal loop" if result.loop else ""
    out = []
    for law in result.laws:
        c = result.chosen(law)
        if c is not None:
            out.append(c.variant(f"tuned_{law}", f"{label(law)}, tuned gains{where} ({c.describe()})", result.loop))
    return out


def nominal_variants(result: TuningResult, setup: Setup) -> list[Variant]:
    """:func:`tuned_variants` for the nominal flight on the single-case ``setup``: a refined observer epsilon is
    its q times the single-case epsilon (as the campaign's is q times the campaign's)."""
    out = []
    for v in tuned_variants(result):
        c = result.chosen(v.law)
        out.append(dataclasses.replace(v, changes={**result.loop, **c.changes(setup.observer.observer_gain_eps)}))
    return out


def default_variants(laws) -> list[Variant]:
    """Each law at the configured gains (what the campaign itself flies)."""
    return [Variant(f"default_{law}", f"{label(law)}, default gains", law) for law in laws]


def fly_on_campaign(config: Config, variants: list[Variant], workers: int = 1):
    """(rows, nominal terminal values) of ``variants`` on the campaign's own (evaluation) draws."""
    setup, reference, draws, factors = variant_inputs(config)
    return fly_variants(variants, setup, reference, draws, factors, workers), \
        fly_variant_nominals(variants, config.setup, reference)


def store_tuning(folder: Path, config: Config, fingerprint: str, laws, workers: int = 1, echo=None,
                 loop: dict | None = None, name: str = TUNING, grid: str | Grid = "default") -> TuningResult:
    """Tune ``laws`` on the tuning draws in the campaign's loop (``loop``: changes to it), fly the tuned gains in
    that loop on the campaign's draws, store both in folder/variants/ (``<name>.json``: the search;
    ``<name>.parquet``: the flown rows)."""
    result = tune(config, laws, workers=workers, loop=loop, grid=grid)
    if echo is not None:
        echo(search_text(result))
    variants = tuned_variants(result)

    setup, reference, draws, factors = variant_inputs(config)
    flown = fly_variants(variants, setup, reference, draws, factors, workers)
    nominal = fly_variant_nominals(nominal_variants(result, config.setup), config.setup, reference)
    write_json({"fingerprint": fingerprint, **result.to_dict()}, variants_path(folder, name).with_suffix(".json"))
    store_variants(folder, flown, variants, nominal, fingerprint, name)
    return result


def load_tuning(folder: Path, name: str = TUNING):
    """(search, flown rows, variants, nominal, fingerprint) stored by :func:`store_tuning`, or None."""
    path = variants_path(folder, name).with_suffix(".json")
    stored = load_variants(folder, name)
    if stored is None or not path.exists():
        return None
    record = read_json(path)
    return (TuningResult.from_dict(record), *stored)


def candidate_table(result: TuningResult, law: str) -> list[list[str]]:
    """The objective of every candidate of ``law`` (km), rows m, columns r; "lost n" or "rejected" otherwise."""
    grid = result.grid
    by = {(c.bandwidth_factor, c.second_factor): c for c in result.of(law) if c.on_grid}
    chosen, on_grid = result.chosen(law), result.chosen_on_grid(law)
    rows = [[f"{law}: bandwidth m (rows), {knobs(law).second_name} r (columns)"] + [f"r = {r:.3g}" for r in grid.second]]
    for m in grid.bandwidth:
        row = [f"m = {m:.3g}"]
        for r in grid.second:
            c = by[(float(m), float(r))]
            tags = [t for t, yes in (("tuned", c is chosen), ("best (m, r)", c is on_grid and c is not chosen),
                                     ("default", c.is_default)) if yes]
            row.append(_cell(c) + (f" ({', '.join(tags)})" if tags else ""))
        rows.append(row)
    return rows


def _cell(c: Candidate) -> str:
    if c.reason:
        return "rejected"
    if c.n_lost:
        return f"lost {c.n_lost}"
    return fmt(c.objective_km, 2)


def refinement_table(result: TuningResult, law: str) -> list[list[str]]:
    """The observer refinement of ``law`` at its best (m, r): the objective (km) for each q; [] if none was flown."""
    refined = result.refined(law)
    if not refined:
        return []
    chosen, on_grid = result.chosen(law), result.chosen_on_grid(law)
    by = {c.observer_factor: c for c in refined}
    by[1.0] = on_grid
    head = [f"{law}: observer epsilon x q at m = {on_grid.bandwidth_factor:.3g}, r = {on_grid.second_factor:.3g}"]
    row = ["objective (km)"]
    for q in result.grid.observer:
        c = by[float(q)]
        eps = c.observer_eps_s if c.observer_eps_s is not None else None
        head.append(f"q = {q:.3g}" + (f" ({eps:.3g} s)" if eps is not None else " (the campaign's)"))
        row.append(_cell(c) + (" (tuned)" if c is chosen else ""))
    return [head, row]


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
                                       + (f", q = {c.observer_factor:.3g}" if result.refined(law) else "")
                                       + (f" (edge of the grid in {' and '.join(edge)})" if edge else ""))
        searched = knobs(law).text + ("; observer eps = q eps_0 at the best (m, r)" if result.refined(law) else "")
        row = [law, searched, d.describe(), "none feasible" if c is None else c.describe(), point,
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
    where = " in the ideal loop" if result.loop else ""
    lines = [f"equal tuning{where} on {result.runs} draws of seed {result.seed} ({result.grid_name} grid, objective "
             f"{OBJECTIVE}):"]
    for law in result.laws:
        c, d = result.chosen(law), result.default(law)
        tuned = "no feasible candidate" if c is None else f"{c.describe()} ({c.objective_km:.2f} km)"
        lines.append(f"  {law}: default {d.describe()} ({d.objective_km:.2f} km) -> tuned {tuned}")
    return "\n".join(lines)


def procedure_text(result: TuningResult) -> str:
    """How the gains were searched: the draws, the objective, the grid, the refinement, the rejection rule."""
    n = {law: len(result.of(law)) for law in result.laws}
    refined = [law for law in result.laws if result.refined(law)]
    loop = (" in the paper's ideal loop (" + "; ".join(f"{s}.{k} = {v!r}" for s, d in result.loop.items()
                                                     for k, v in d.items()) + ")") if result.loop else \
        " in this campaign's own loop"
    text = (f"Every law that declares tuning knobs had its gains searched the same way (`entryguide.comparison.tuning`, rerun "
            f"with `python scripts/tune_gains.py`){loop} on {result.runs} tuning draws of seed {result.seed} "
            f"(sampling `{result.sampling}`), not on the evaluation draws of this campaign (seed "
            f"{result.evaluation_seed}); the objective is {OBJECTIVE_TEXT}. The {result.grid_name} grid is the same "
            f"for every law ({', '.join(f'{v} candidates of {k}' for k, v in n.items())}): {result.grid.describe()}.")
    if refined:
        text += (f" The observer refinement ({', '.join(refined)}: the laws whose observer is the shared high-gain "
                 f"one) flies {len(result.grid.refined)} more candidates per law, at the best (m, r) only, so it "
                 "keeps that choice and changes only the observer epsilon.")
    return text + (" A candidate is rejected unflown when its set-up fails the configuration checks (ranges, "
                   "Hurwitz, RK4 stability of the law's modes, of its drag-error poles and of the observer).")
