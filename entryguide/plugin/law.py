"""What a guidance law is to the framework: the :class:`Law` specification a law package declares.

A law is a package (or a module) that defines one ``Law`` and registers it under the entry-point
group ``entryguide.laws`` of its distribution, one entry per law named as the law::

    [project.entry-points."entryguide.laws"]
    pd-drag = "entryguide.laws.pd_drag:LAW"

The laws of this project register exactly so (``pyproject.toml``), and so does a third party's
(:mod:`entryguide.plugin.registry` reads the group with :mod:`importlib.metadata`).  The kernels a
``Law`` names follow the contract of :mod:`entryguide.core.contract`; everything else here is plain
Python the framework reads: the parameters (its config section ``[<name>]``, units in the keys) and
their checks, its safeguard presets, tuning knobs, report wording, colour, and what it declares it
reads (the observer's gains, the reference's rates).

A law's kernels are compiled with :func:`njit` (re-exported here from the project's jit policy, so that a
third party's law is cached and keyed as this project's are).  Slots are derived from the lists, never
numbered by hand: ``P_K1 = parameter_slot(PARAMETERS,
"k1_per_s2")`` is ``P_LAW0 + i`` for the i-th parameter (read in SI by the kernels), and likewise
:func:`state_slot` (``Y_LAW0 + i``) and :func:`diagnostic_slot` (``A_LAW0 + i``); registration checks
that every block fits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from entryguide._jit import njit  # noqa: F401 - a law's kernels are compiled with the project's policy and cache
from entryguide.core import layout as ly
from entryguide.core.contract import LawSpecError

__all__ = ["Law", "LawSpecError", "Param", "Tuning", "diagnostic_slot", "njit", "parameter_slot",
           "second_order_tuning", "state_slot", "validate"]


class Param(NamedTuple):
    """One parameter of a law: config key (unit in the name), default, range, unit, doc.

    ``si`` converts the config value to the SI value the kernel reads
    (e.g. pi/180 for a ``_deg`` key).  ``default`` None means "derived": the law's
    ``derived_default(name, setup)`` gives it, or, when ``derived_from`` names a Python
    function outside ``core`` ("package.module:function", called as ``function(setup)``),
    that function does (e.g. a value of the designed reference trajectory).

    ``choices``: a choice parameter (non-empty tuple of names): the config shows one of the names
    (``default`` is one of them), and the kernel reads its position in ``choices`` as a float
    (0.0, 1.0, ...); ``lo``, ``hi`` and ``si`` are then unused.
    """

    name: str
    default: float | str | None
    lo: float
    hi: float
    unit: str = "-"
    doc: str = ""
    lo_open: bool = False
    hi_open: bool = False
    si: float = 1.0
    derived_from: str = ""
    choices: tuple = ()


@dataclass(frozen=True)
class Tuning:
    """A law's knobs for the equal-tuning search (:mod:`entryguide.comparison.tuning`), in config units.

    ``gains(values, m, r)``: the parameters at grid point (m, r) around the resolved ``values``,
    m multiplying the bandwidth of every drag-error pole, r the law's second gain;
    ``poles(values)``: the poles of its ideal drag-error dynamics, 1/s (checked against the RK4
    step); ``describe(params)``: the gains as text; ``text``: how (m, r) set them;
    ``second_name``: what r multiplies.  A law whose high-gain observer is the shared one
    (``observer`` True and ``"observer"`` in ``uses``) also has the campaign's observer epsilon
    refined by the engine at its chosen (m, r); a law whose observer gains are its own
    parameters sets them through ``gains`` (m, r) instead.
    """

    gains: Callable
    poles: Callable
    describe: Callable
    text: str
    second_name: str


def second_order_tuning(k1: str, k2: str, short1: str, short2: str) -> Tuning:
    """The knobs of a law whose ideal drag-error dynamics are s^2 + k2 s + k1 (parameters named ``k1``, 1/s^2,
    and ``k2``, 1/s): k1 m^2, k2 m r, i.e. natural frequency x m and damping ratio x r; ``short1``, ``short2``
    name them in text."""
    def gains(values, m, r):
        return {k1: m * m * values[k1], k2: m * r * values[k2]}

    def poles(values):
        return np.roots([1.0, values[k2], values[k1]])

    def describe(params):
        return f"{short1} {params[k1]:.4g} 1/s^2, {short2} {params[k2]:.4g} 1/s"

    return Tuning(gains, poles, describe,
                  f"{short1} = m^2 {short1}_0, {short2} = m r {short2}_0 (bandwidth x m, damping ratio x r)",
                  "damping ratio")


@dataclass(frozen=True)
class Law:
    """The specification of one guidance law; the defaults are what most laws share.

    Metadata is plain Python, read by the registry :mod:`entryguide.plugin.registry`; the kernels are
    numba functions (:mod:`entryguide.core.contract`).
    """

    name: str  #: the config section and the ``--law`` name
    label: str  #: tables and figures
    source: str  #: the paper and equations it implements
    command: Callable  #: kernel: the cos(sigma) demand before saturation
    derivatives: Callable | None = None  #: kernel: the states' derivatives (None: no states)
    activate: Callable | None = None  #: kernel: reset as the feedback switches on (None: nothing)
    cycle: Callable | None = None  #: kernel: discrete update at a guidance cycle (None: an ODE law)
    project: Callable | None = None  #: kernel: keep the states in their bounds (None: nothing)
    parameters: tuple = ()  #: :class:`Param` tuple; parameter i is prm[P_LAW0 + i] (SI)
    states: tuple = ()  #: column names (units in them) of y[Y_LAW0 + i]
    diagnostics: tuple = ()  #: column names of aux[A_LAW0 + i]
    feedback: bool = True  #: feedback on once the sensed drag reaches safeguards.activation_drag_ms2
    idealised: bool = False  #: reads what no vehicle measures (every table says so)
    configurable: bool = True  #: has a config section of its parameters
    cycle_parameter: str | None = None  #: parameter giving the law its own guidance cycle, s
    monitor: str | None = None  #: runs.parquet column of the peak |aux[A_MONITOR]|
    table_builder: str | None = None  #: "package.module:function(setup)" -> the 2-D table ``tab``
    derived_default: Callable | None = None  #: (name, setup) -> the value of a derived parameter
    check_parameters: Callable | None = None  #: (values, setup, rk4_stable) -> None or (key, message)
    constant_bank: Callable | None = None  #: bank_deg -> parameters flying that constant bank (no reference)
    observer: bool = False  #: estimates the drag rate (aux[A_DRAG_RATE_HAT]): the report's observer panel
    uses: tuple = ()  #: shared config sections it reads (the report's set-up rows), e.g. ("observer",)
    color: str | None = None  #: its colour in figures (None: the next free one)
    tuning: Tuning | None = None  #: its knobs for the equal tuning (None: not tuned)
    default_campaign: bool = False  #: flown by default (the built-in configuration's laws)
    reading: str = ""  #: what its statistics mean (e.g. where its model is the plant's), shown beside them in reports
    order: float = math.inf  #: its place in listings (``entryguide laws``, ``--law all``); ties by name
    #: ``[safeguards] preset`` name -> the values of its parameters that preset sets (None: it sets none)
    safeguard_preset: Callable | None = None
    #: resolved parameter values -> whether its kernels read the reference's slope and jerk
    #: (``meas[M_DRAG_REF_SLOPE]``, ``meas[M_DRAG_JERK_REF]``; computed only for a law that asks)
    reference_rates: Callable | None = None
    #: ((old "section.key", its key in this law's section), ...): keys of older configurations it took over
    moved_keys: tuple = ()


def _slot(first: int, names, name: str, what: str) -> int:
    keys = [x.name if isinstance(x, Param) else x for x in names]
    if name not in keys:
        raise LawSpecError(f"no {what} named {name!r} in {keys}")
    return first + keys.index(name)


def parameter_slot(parameters, name: str) -> int:
    """The slot prm[P_LAW0 + i] of the parameter ``name`` in a law's ``parameters``."""
    return _slot(ly.P_LAW0, parameters, name, "parameter")


def state_slot(states, name: str) -> int:
    """The slot y[Y_LAW0 + i] of the state ``name`` in a law's ``states``."""
    return _slot(ly.Y_LAW0, states, name, "state")


def diagnostic_slot(diagnostics, name: str) -> int:
    """The slot aux[A_LAW0 + i] of the diagnostic ``name`` in a law's ``diagnostics``."""
    return _slot(ly.A_LAW0, diagnostics, name, "diagnostic")


def validate(law, origin: str = "") -> Law:
    """``law`` if it is a well-formed :class:`Law`; a LawSpecError naming the law (or ``origin``, where it was
    found) and the field at fault otherwise."""
    if not isinstance(law, Law):
        raise LawSpecError(f"{origin or 'a law'}: must be an entryguide.plugin.law.Law, got {type(law).__name__}")

    def fail(field, message):
        raise LawSpecError(f"law {law.name or origin!r}: {field}: {message}")

    for field in ("name", "label", "source"):
        if not isinstance(getattr(law, field), str) or not getattr(law, field).strip():
            fail(field, "must be a non-empty string")
    if law.command is None:
        fail("command", "a law needs a command kernel")
    for field, items, block in (("parameters", law.parameters, ly.N_LAW_PARAM), ("states", law.states, ly.N_LAW_STATE),
                                ("diagnostics", law.diagnostics, ly.N_LAW_AUX)):
        if len(items) > block:
            fail(field, f"{len(items)} do not fit the block of {block}")
    names = [p.name for p in law.parameters]
    for p in law.parameters:
        if not isinstance(p, Param):
            fail("parameters", f"{p!r} is not a Param")
        if p.default is None and law.derived_default is None and not p.derived_from:
            fail("parameters", f"{p.name} has no default, no derived_default and no derived_from")
        if p.choices and p.default not in p.choices:
            fail("parameters", f"{p.name}: default {p.default!r} is not one of its choices {list(p.choices)}")
    if len(set(names)) != len(names):
        fail("parameters", "names must be unique")
    if law.cycle_parameter is not None and law.cycle_parameter not in names:
        fail("cycle_parameter", f"{law.cycle_parameter!r} is not one of its parameters {names}")
    if law.configurable and not law.parameters:
        fail("configurable", "a configurable law needs parameters")
    for old, new in law.moved_keys:
        if new not in names:
            fail("moved_keys", f"{old!r} moved to {new!r}, which is not one of its parameters {names}")
    return law
