"""The Python law registry (entryguide/plugin/registry.py): parameter dataclasses, ranges, packing into the SI slots of
core/layout.py, derived defaults and config sections.  Every test iterates over the registry and checks a
property, so a law added later is checked too and breaks nothing here.

Oracles: the SI factor of each unit written again (:data:`SI_OF_UNIT`), and this project's derived defaults written
again from the paper's values (:data:`DERIVED_DEFAULTS`), not read back from the laws' own functions: a law of this
project that derives a default adds its value there (a third party's law is checked against its own function)."""
import dataclasses
import math
import pickle
import sys
import tomllib
from pathlib import Path

import numba
import numpy as np
import pytest

from entryguide.config.model import Setup
from entryguide.config.parse import ConfigError, config_from_dict
from entryguide.core import layout as ly
from entryguide.plugin import registry
from entryguide.plugin.law import Param
from entryguide.plugin.registry import call

SPECS = list(registry.REGISTRY.values())
IDS = [s.name for s in SPECS]
#: the laws this project's pyproject.toml registers (a third party's law installed beside them is not one)
PROJECT_LAWS = set(tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
                   ["project"]["entry-points"]["entryguide.laws"])
#: the config unit of a parameter -> the factor to the SI value the kernel reads
SI_OF_UNIT = {"deg": math.pi / 180.0, "km": 1e3, "%": 1e-2}  # any other unit: 1 (the config's unit is SI)
_NUSSBAUM = {"alpha1": 1.982, "alpha2": 3.0, "alpha3": 0.1, "eps0": 6.5, "gstar_max": 1.0}  # [nussbaum] defaults
_FNPEG = {"bank_final_deg": 47.348373657172225,  # the reference's bank at V_f (tests/test_golden.py)
          "downrange_target_km": 723.32, "altitude_final_km": 10.0}  # Table 1's targets
#: this project's derived defaults at the default set-up, written again: law -> parameter -> value
DERIVED_DEFAULTS = {
    "hgogl": {"k1_per_s2": 3.0 / 6.5**2, "k2_per_s": 1.982 / 6.5},  # alpha2 / eps0^2, alpha1 / eps0 of [nussbaum]
    "state-feedback": _NUSSBAUM,  # the paper's law's values of the same name
    "eso": {"omega_c_per_s": math.sqrt(3.0) / 6.5, "omega_o_per_s": 4.0 * math.sqrt(3.0) / 6.5},  # w_c, 4 w_c
    "fnpeg": _FNPEG,
    "fnpeg-adaptive": _FNPEG,
}


def _in_range(value, p):
    above = value > p.lo if p.lo_open else value >= p.lo
    below = value < p.hi if p.hi_open else value <= p.hi
    return above and below


def test_registry_is_every_entry_point_the_project_declares_in_its_order():
    """Oracle: pyproject.toml's own [project.entry-points."entryguide.laws"], read as TOML (each entry named as its
    law, its object that law's LAW), listed by the laws' declared order: the paper's two first."""
    import importlib
    import tomllib
    from pathlib import Path

    declared = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    entries = declared["project"]["entry-points"]["entryguide.laws"]
    assert set(IDS) >= set(entries)  # a third party's law installed beside them would be listed too
    for name, target in entries.items():
        module, _, attr = target.partition(":")
        assert registry.get(name).law is getattr(importlib.import_module(module), attr)
    orders = [registry.get(n).law.order for n in IDS]
    assert orders == sorted(orders) and IDS[:2] == ["nussbaum", "hgogl"]
    assert len(set(IDS)) == len(IDS)
    for s in SPECS:
        assert registry.get(s.name) is s and s.attribute == s.name.replace("-", "_")


def test_unknown_law_names_the_allowed_ones():
    with pytest.raises(ValueError, match="unknown law 'no-such-law'; allowed: ") as info:
        registry.get("no-such-law")
    for name in registry.USER_LAWS:
        assert repr(name) in str(info.value)
    assert registry.label("no-such-law") == "no-such-law"


def test_law_groups_are_subsets_defined_by_their_flags():
    assert set(registry.USER_LAWS) <= set(IDS) and set(registry.CAMPAIGN_LAWS) <= set(registry.USER_LAWS)
    assert set(registry.CONFIG_LAWS) == {s.name for s in SPECS if s.law.configurable}
    assert "linear-bank" not in registry.USER_LAWS  # the reference designer's own profile is not registered
    fields = {f.name for f in dataclasses.fields(registry.LawParameters)}
    assert fields == {registry.get(n).attribute for n in registry.CONFIG_LAWS}


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_module_metadata_fits_the_layout_blocks(spec):
    m = spec.law
    for attr in ("name", "label", "source"):
        assert isinstance(getattr(m, attr), str) and getattr(m, attr)
    assert len(m.parameters) <= ly.N_LAW_PARAM
    assert len(m.states) <= ly.N_LAW_STATE and len(m.diagnostics) <= ly.N_LAW_AUX
    assert all(isinstance(p, Param) for p in m.parameters)
    assert len({p.name for p in m.parameters}) == len(m.parameters)
    assert m.cycle_parameter is None or m.cycle_parameter in {p.name for p in m.parameters}
    assert callable(m.command)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_module_slot_names_lie_inside_the_laws_own_blocks(spec):
    """Y_*, P_*, A_* integers a module defines name its own slots: inside its block, one name per slot."""
    m = sys.modules[spec.law.command.__module__]  # the law's module: its slot constants
    law = spec.law
    blocks = {"Y_": (ly.Y_LAW0, len(law.states)), "P_": (ly.P_LAW0, len(law.parameters)),
              "A_": (ly.A_LAW0, len(law.diagnostics))}
    for prefix, (first, n) in blocks.items():
        slots = [v for k, v in vars(m).items() if k.startswith(prefix) and type(v) is int]
        assert all(first <= v < first + n for v in slots), (prefix, slots)
        assert len(set(slots)) == len(slots), prefix


def test_layout_blocks_do_not_overlap():
    """The generic slots of each array are distinct and end where the law's block begins; the state's
    navigation block (issue 35: the navigated plant, N_PLANT slots, and the held accelerometer noise) follows it."""
    for prefix, law0, total, n_law in (("Y_", ly.Y_LAW0, ly.Y_NAV0, ly.N_LAW_STATE),
                                        ("P_", ly.P_LAW0, ly.N_PARAM, ly.N_LAW_PARAM),
                                        ("A_", ly.A_LAW0, ly.A_SWITCH0, ly.N_LAW_AUX)):
        generic = sorted(v for k, v in vars(ly).items() if k.startswith(prefix) and k != prefix + "LAW0"
                         and k != "A_SWITCH0" and not k.startswith("Y_NAV") and type(v) is int)
        assert generic == list(range(law0)), prefix  # 0 .. law0-1, each once
        assert total == law0 + n_law
    assert (ly.Y_NAV_NOISE_D, ly.Y_NAV_NOISE_L, ly.N_STATE) == (ly.Y_NAV0 + ly.N_PLANT, ly.Y_NAV0 + ly.N_PLANT + 1,
                                                                  ly.Y_NAV0 + ly.N_PLANT + 2)
    assert ly.N_AUX == ly.A_SWITCH0 + ly.N_SWITCH
    m_slots = sorted(v for k, v in vars(ly).items() if k.startswith("M_") and type(v) is int)
    assert m_slots == list(range(ly.N_MEAS))


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_parameter_dataclass_mirrors_the_modules_parameters(spec):
    fields = dataclasses.fields(spec.parameters)
    assert [f.name for f in fields] == [p.name for p in spec.law.parameters]
    instance = spec.parameters()
    for f, p in zip(fields, spec.law.parameters):
        assert getattr(instance, f.name) == p.default
        if p.choices:  # a choice: its names, no range
            assert f.metadata["choices"] == tuple(p.choices) and p.default in p.choices
            continue
        assert (f.metadata["lo"], f.metadata["hi"], f.metadata["unit"]) == (p.lo, p.hi, p.unit)
        assert (f.metadata["lo_open"], f.metadata["hi_open"]) == (p.lo_open, p.hi_open)
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(instance, fields[0].name, 1.0) if fields else setattr(instance, "x", 1.0)
    assert pickle.loads(pickle.dumps(instance)) == instance  # workers and Dask receive them by name


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_defaults_and_derived_defaults_lie_in_their_ranges(spec, setup):
    resolved = spec.resolved(setup)
    assert list(resolved) == [p.name for p in spec.law.parameters]
    for p in spec.law.parameters:
        value = resolved[p.name]
        if p.choices:
            assert value == p.default and value in p.choices, p.name
            continue
        assert isinstance(value, float) and math.isfinite(value), p.name
        assert _in_range(value, p), (p.name, value)
        if p.default is not None:
            assert value == p.default
        elif spec.name in PROJECT_LAWS:  # derived: the value written again
            assert value == pytest.approx(DERIVED_DEFAULTS[spec.name][p.name], rel=1e-12), p.name
        else:  # a third party's law: its own function (or the one it names) is all there is to compare with
            expected = call(p.derived_from, setup) if p.derived_from else spec.law.derived_default(p.name, setup)
            assert value == float(expected)


def test_every_derived_default_of_the_projects_laws_is_written_again_here():
    derived = {s.name: {p.name for p in s.law.parameters if p.default is None}
               for s in SPECS if s.name in PROJECT_LAWS}
    assert {law: names for law, names in derived.items() if names} == {
        law: set(values) for law, values in DERIVED_DEFAULTS.items()}


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_pack_writes_the_si_values_into_the_law_block_and_nothing_else(spec, setup):
    """prm[P_LAW0 + i] = value_i times its unit's SI factor (degrees in radians, km in m, % as a fraction), the
    feedback flag and the law's own cycle."""
    prm = np.full(ly.N_PARAM, -7.0)
    spec.pack(setup, prm)
    resolved = spec.resolved(setup)
    n = len(spec.law.parameters)
    for i, p in enumerate(spec.law.parameters):
        if p.name.endswith("_deg") or p.name.endswith("_km") or p.name.endswith("_pct"):
            assert p.unit == {"_deg": "deg", "_km": "km", "_pct": "%"}[p.name[p.name.rindex("_"):]], p.name
        if p.choices:  # the kernel reads the choice's position
            assert prm[ly.P_LAW0 + i] == float(p.choices.index(resolved[p.name])), p.name
            continue
        si = SI_OF_UNIT.get(p.unit, 1.0)
        assert prm[ly.P_LAW0 + i] == pytest.approx(resolved[p.name] * si, rel=1e-15), p.name
    assert prm[ly.P_LAW_FEEDBACK] == (1.0 if spec.law.feedback else 0.0)
    cycle = spec.law.cycle_parameter
    assert prm[ly.P_LAW_CYCLE] == (resolved[cycle] if cycle else 0.0)
    rates = spec.law.reference_rates  # the sensing gives the reference's slope and jerk to a law that reads them
    assert prm[ly.P_REF_RATES] == (1.0 if rates is not None and rates(resolved) else 0.0)
    untouched = np.ones(ly.N_PARAM, bool)
    untouched[[ly.P_LAW_FEEDBACK, ly.P_LAW_CYCLE, ly.P_REF_RATES]] = False
    untouched[ly.P_LAW0:ly.P_LAW0 + n] = False
    assert (prm[untouched] == -7.0).all()


@pytest.mark.parametrize("spec", [s for s in SPECS if s.configurable], ids=[s.name for s in SPECS if s.configurable])
def test_config_section_enforces_each_parameters_range(spec):
    """Each parameter of a configurable law: a value outside its range is a ConfigError naming the key;
    an in-range value reaches the setup's law parameters."""
    for p in spec.law.parameters:
        outside = p.hi + abs(p.hi) + 1.0 if math.isfinite(p.hi) else p.lo - abs(p.lo) - 1.0
        with pytest.raises(ConfigError, match=p.name):
            config_from_dict({spec.name: {p.name: outside}})
        if p.choices:  # a name that is not one of its choices
            with pytest.raises(ConfigError, match=p.name):
                config_from_dict({spec.name: {p.name: "not-a-choice"}})
    values = spec.resolved(Setup())  # the defaults, derived ones filled in, given explicitly
    config = config_from_dict({spec.name: values})
    assert dataclasses.asdict(getattr(config.setup.laws, spec.attribute)) == values


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_idealised_laws_are_labelled_so(spec):
    assert registry.label(spec.name) == (f"{spec.label} (idealisation)" if spec.idealised else spec.label)


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="a plain-Python kernel is not typed")
def test_a_kernel_that_does_not_fit_the_contract_is_refused_naming_the_law_and_the_kernel():
    from entryguide._jit import njit
    from entryguide.core.contract import LawSpecError, kernels
    from entryguide.plugin.law import Law

    @njit
    def command(t, y, meas, prm, tab, aux):
        return 0.0

    @njit
    def derivatives(t, y):  # two arguments where the loop passes seven
        return

    bad = Law(name="bad-arity", label="Bad", source="a test", command=command, derivatives=derivatives)
    with pytest.raises(LawSpecError, match=r"law 'bad-arity': derivatives: does not compile for the loop's signature"):
        kernels(bad)
    ok = kernels(Law(name="fits", label="Fits", source="a test", command=command))
    assert ok[0] is command and len(ok) == 5
