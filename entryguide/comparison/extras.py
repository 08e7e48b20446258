"""The flights a comparison adds to a campaign, sequenced in one place: nominal cases, the equal tuning, the
ideal loop (at default and at tuned gains), each study's extras.

``compare-laws`` (:mod:`entryguide.compare`) and ``report --fly-nominal`` both call :func:`fly_extras`,
with the campaign's worker count and backend: on a Dask backend the extras fly on that cluster too (one
connection for all of them); the report reads what they stored and flies nothing.  The extras are
steps (:func:`extra_steps`), each named and stored on its own, so that a comparison interrupted among
them resumes at the first one it has not finished (``done``), none flown twice.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Callable

from entryguide.campaign.backends import open_backend
from entryguide.campaign.store import read_campaign_file
from entryguide.comparison.tuning import TUNING, TUNING_IDEAL_LOOP, store_tuning
from entryguide.comparison.variants import Variant, fly_variant_nominals, fly_variants, store_variants, variant_inputs
from entryguide.config.model import Setup
from entryguide.errors import CampaignError
from entryguide.flight.reference import build_reference
from entryguide.flight.simulate import fly_entry
from entryguide.io import parquet_metadata, write_parquet
from entryguide.plugin.registry import constant_bank_law, tuned_laws
from entryguide.plugin.study import ExtrasContext

NOMINAL_DIR = "nominal"
REFERENCE = "reference"  #: nominal/reference.parquet: the reference bank history flown open loop
IDEAL_LOOP = "ideal_loop"  #: variants/ideal_loop.parquet: the campaign's laws in the ideal loop, same draws
OTHER_TRIGGER = "other_trigger"  #: variants/other_trigger.parquet: the laws with the other parachute trigger


def store_nominal(folder: Path, setup: Setup, laws: list[str]) -> None:
    """Fly the nominal case of every law (and the reference bank open loop) into folder/nominal/.

    The reference case is the law that flies a constant bank (``Law.constant_bank``) at its default
    parameters, which fly the reference bank history.
    """
    reference = build_reference(setup)
    step = setup.numerics.record_step_s
    cases = [(REFERENCE, constant_bank_law().name)] + [(law, law) for law in laws]
    for name, law in cases:
        f = fly_entry(setup, law, reference=reference, record_step_s=step)
        write_parquet(f.trajectory, Path(folder) / NOMINAL_DIR / f"{name}.parquet", {"terminal": f.terminal, "law": law})


def load_nominal(folder: Path, laws: list[str]) -> tuple[dict, dict]:
    """The stored nominal trajectories and terminal values; CampaignError if absent."""
    trajectories, terminal = {}, {}
    for name in [REFERENCE] + laws:
        path = Path(folder) / NOMINAL_DIR / f"{name}.parquet"
        if not path.exists():
            raise CampaignError(f"{folder} holds no nominal flight of '{name}' (a montecarlo folder?); "
                                f"add them with: entryguide report {folder} --fly-nominal")
        fix = f"fly the nominal cases again with: entryguide report {folder} --fly-nominal"
        trajectories[name] = read_campaign_file(path, fix)
        terminal[name] = parquet_metadata(path).get("terminal")
        if not isinstance(terminal[name], dict):
            raise CampaignError(f"{path} is damaged (no terminal values); {fix}")
    return trajectories, terminal


def ideal_loop_changes() -> dict:
    """The changes that make a loop the paper's: continuous law, ideal actuator, fixed bank sign."""
    return {"guidance": {"cycle_s": 0.0}, "actuator": {"model": "ideal"}, "lateral": {"reversals": False}}


def flight_like(setup: Setup) -> bool:
    """Whether the set-up's loop is not the paper's (a guidance cycle, an actuator or reversals)."""
    return setup.guidance.cycle_s > 0.0 or setup.actuator.model != "ideal" or setup.lateral.reversals


def store_ideal_loop(folder: Path, config, fingerprint: str, workers: int = 1) -> None:
    """For a flight-like loop: fly the campaign's laws in the paper's ideal loop on the same draws."""
    setup, reference, draws, inputs = variant_inputs(config)
    variants = [Variant(law, f"{law}, ideal loop", law, ideal_loop_changes()) for law in config.montecarlo.laws]
    flown = fly_variants(variants, setup, reference, draws, inputs, workers)
    nominal = fly_variant_nominals(variants, config.setup, reference)
    store_variants(folder, flown, variants, nominal, fingerprint, name=IDEAL_LOOP)


def other_trigger(setup: Setup) -> str:
    """The parachute trigger a comparison flies beside the campaign's ([targets.deploy] compare_triggers)."""
    return "range" if setup.targets.deploy.trigger == "velocity" else "velocity"


def store_other_trigger(folder: Path, config, fingerprint: str, workers: int = 1) -> None:
    """Fly the campaign's laws with the other parachute trigger on the same draws (Dutta & Way's comparison)."""
    setup, reference, draws, inputs = variant_inputs(config)
    trigger = other_trigger(config.setup)
    box = replace(config.setup.targets.deploy, trigger=trigger)
    variants = [Variant(law, f"{law}, {trigger} trigger", law, {"targets": {"deploy": box}},
                        note=f"targets.deploy.trigger = {trigger!r}") for law in config.montecarlo.laws]
    flown = fly_variants(variants, setup, reference, draws, inputs, workers)
    nominal = fly_variant_nominals(variants, config.setup, reference)
    store_variants(folder, flown, variants, nominal, fingerprint, name=OTHER_TRIGGER)


def tuning_laws(laws) -> list[str]:
    """The laws a comparison tunes: those that declare knobs (``Law.tuning``), when there are at least two of them
    (one law alone has nothing to be compared with at equal tuning)."""
    tunable = tuned_laws(laws)
    return tunable if len(tunable) >= 2 else []


@contextmanager
def _flying_on(backend, workers: int):
    """What the extras' batches fly on: ``workers`` local processes (a pool per batch), or, for a Dask
    ``backend`` (a :class:`~entryguide.campaign.backends.BackendChoice`), that cluster, connected once."""
    if backend is None or backend.name == "local":
        yield workers
        return
    with open_backend(backend) as opened:
        yield opened


def extra_steps(folder: Path, plan, studies=()) -> list[tuple[str, str, Callable]]:
    """The extra flights of a comparison as steps (name, what it flies, ``fly(workers, say)``), in order: the nominal
    flight of every law, the equal tuning of the laws that declare knobs (in the campaign's own loop), the same laws
    in the ideal loop (for a flight-like loop; at the default gains and tuned again in that loop), and the extra
    flights of every study that applies to the campaign's laws."""
    config, laws = plan.config, list(plan.laws)
    tuned = tuning_laws(laws)
    steps = [("nominal", "nominal flights: every law and the reference bank, undispersed",
              lambda workers, say: store_nominal(folder, config.setup, laws))]  # single-case observer epsilon
    if tuned:
        steps.append((TUNING, f"equal tuning: the gains of {', '.join(tuned)} searched in this campaign's loop on other "
                      "draws (seed + 1), then flown on the same draws",
                      lambda workers, say: store_tuning(folder, config, plan.fingerprint, tuned, workers, say,
                                                        name=TUNING)))
    if flight_like(config.setup):
        steps.append((IDEAL_LOOP, "what realism costs: the same laws in the paper's ideal loop, on the same draws",
                      lambda workers, say: store_ideal_loop(folder, config, plan.fingerprint, workers)))
        if tuned:
            steps.append((TUNING_IDEAL_LOOP, "what realism costs at tuned gains: the same laws tuned again in the "
                          "ideal loop",
                          lambda workers, say: store_tuning(folder, config, plan.fingerprint, tuned, workers, say,
                                                            loop=ideal_loop_changes(), name=TUNING_IDEAL_LOOP)))
    if config.setup.targets.deploy.compare_triggers:
        steps.append((OTHER_TRIGGER, f"the other parachute trigger: every law with the {other_trigger(config.setup)} "
                      "trigger, on the same draws",
                      lambda workers, say: store_other_trigger(folder, config, plan.fingerprint, workers)))
    for study in studies:
        if study.applies(laws):
            steps.append((f"study:{study.name}", f"{study.title or study.name}: its extra flights",
                          lambda workers, say, study=study: study.fly(ExtrasContext(Path(folder), config,
                                                                                    plan.fingerprint, workers, say))))
    return steps


def fly_extras(folder: Path, plan, workers: int, studies=(), say=lambda message: None, backend=None,
               done=frozenset(), on_done: Callable[[str], None] = lambda name: None) -> None:
    """Fly and store every step of :func:`extra_steps` not in ``done`` (calling ``on_done(name)`` after each), on
    ``workers`` processes, or on ``backend`` (the campaign's :class:`~entryguide.campaign.backends.BackendChoice`)
    when it is Dask."""
    steps = [step for step in extra_steps(folder, plan, studies) if step[0] not in done]
    if not steps:
        return
    with _flying_on(backend, workers) as runner:
        for name, what, fly in steps:
            say(what)
            fly(runner, say)
            on_done(name)
