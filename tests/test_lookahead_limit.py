"""scripts/lookahead_limit.py: its oracle predictor reads the truth it claims to read, and flies fnpeg's code.

Oracles: the plant's density written again here (f_rho rho0 exp(-h / (f_hs hs)) q(h), q at a node of
the run's profile equal to the node's value) over the nominal model's, and fnpeg's own predictor fed
the constant ratio that the factors give when the run has no shape and no scale-height error.
"""
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from entryguide.core import layout as ly
from entryguide.core.laws import fnpeg
from entryguide.model import AtmospherePerturbation, Setup, parameter_vector
from entryguide.dispersions import DispersionModel, run_parameters

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def la():
    spec = importlib.util.spec_from_file_location("lookahead_limit", ROOT / "scripts" / "lookahead_limit.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # numba's cache finds a kernel's module by name
    spec.loader.exec_module(module)
    return module


def _run(shape: bool, hs_factor: float = 1.0):
    """One run's parameters: mass 1.04, density 0.9, C_L 1.06, C_D 0.95, a scale-height factor, a 5 % shape."""
    import pandas as pd

    prm = parameter_vector(Setup(), "fnpeg-adaptive")
    draws = pd.DataFrame({"mass_factor": [1.04], "density_factor": [0.9], "cl_factor": [1.06], "cd_factor": [0.95],
                          "scale_height_factor": [hs_factor], "atmosphere_seed": [12345]})
    model = DispersionModel(AtmospherePerturbation(model="gauss-markov", sigma_pct=5.0, correlation_km=10.0)
                            if shape else AtmospherePerturbation())
    return np.ascontiguousarray(run_parameters(prm, draws, model)[0])


def _truth(prm, h, q):
    """The plant's drag over the nominal model's at altitude h with the shape q (Eq. 7 and 6b written again)."""
    hs, f_hs = prm[ly.P_HS], prm[ly.P_HS_FACTOR]
    return (prm[ly.P_DENSITY_FACTOR] * math.exp(-h / (hs * f_hs)) * q / math.exp(-h / hs)
            * prm[ly.P_CD_FACTOR] / prm[ly.P_MASS_FACTOR])


def test_the_oracle_reads_the_plant_above_h_c_and_the_conditional_mean_below(la):
    prm = _run(shape=True, hs_factor=1.015)
    assert prm[ly.P_ATM_N] > 0 and prm[ly.P_HS_FACTOR] == 1.015
    h0, dh = prm[ly.P_ATM_H0], prm[ly.P_ATM_DH]
    nodes = prm[ly.N_PARAM:ly.N_PARAM + int(prm[ly.P_ATM_N])]
    assert np.std(nodes) > 0.01  # a real shape
    i_c, decay = 30, 10e3
    h_c = h0 + i_c * dh
    for i in (i_c, i_c + 7, i_c + 40):  # at and above h_c: the truth, node by node
        assert la.oracle_ratio(h0 + i * dh, (h_c, decay, 0.0, 0.0, 0.0), prm) == pytest.approx(
            _truth(prm, h0 + i * dh, nodes[i]), rel=1e-12)
    for i in (i_c - 3, i_c - 12):  # below: the trend exactly, the shape relaxing from q(h_c) over the decay
        h = h0 + i * dh
        expected = _truth(prm, h, 1.0 + (nodes[i_c] - 1.0) * math.exp(-(h_c - h) / decay))
        assert la.oracle_ratio(h, (h_c, decay, 0.0, 0.0, 0.0), prm) == pytest.approx(expected, rel=1e-12)
        assert abs(expected - _truth(prm, h, nodes[i])) > 1e-6  # not the truth there


def test_the_oracle_module_is_fnpeg_with_its_predictor_replaced_and_fnpeg_is_untouched(la):
    """Without a shape or a scale-height error the truth is fnpeg's constant ratio f_rho C_D / m and its L/D
    ratio C_L / C_D: the oracle copy's prediction is then fnpeg's own with those ratios, to rounding."""
    oracle = la.oracle_module()
    assert oracle.predictor_rates is la.oracle_rates and fnpeg.predictor_rates is not la.oracle_rates
    code = [getattr(f, "py_func", f).__code__.co_code for f in (oracle.correct, fnpeg.correct)]
    assert code[0] == code[1]  # fnpeg.py's corrector run again, not a copy
    prm = _run(shape=False)
    k_drag = prm[ly.P_DENSITY_FACTOR] * prm[ly.P_CD_FACTOR] / prm[ly.P_MASS_FACTOR]
    k_lod = prm[ly.P_CL_FACTOR] / prm[ly.P_CD_FACTOR]
    r, v, gam = prm[ly.P_R0] + 40e3, 5500.0, math.radians(-9.0)
    e0 = fnpeg.energy(r, v, prm[ly.P_MU])
    ef = fnpeg.energy(prm[ly.P_R0] + 10e3, prm[ly.P_V_FINAL], prm[ly.P_MU])
    sigma0, sigmaf = math.radians(55.0), math.radians(60.0)
    own = fnpeg.predict(r, v, gam, 0.0, sigma0, e0, ef, sigmaf, fnpeg.constant_ratio(k_drag), k_lod, 2.0, 500.0,
                        prm)
    seen = oracle.predict(r, v, gam, 0.0, sigma0, e0, ef, sigmaf, (0.0, 10e3, 0.0, 0.0, 0.0), 1.0, 2.0, 500.0, prm)
    assert own[1] == seen[1] == fnpeg.PRED_VF and own[2] == seen[2]
    assert seen[0] == pytest.approx(own[0], rel=1e-12)
    wrong = fnpeg.predict(r, v, gam, 0.0, sigma0, e0, ef, sigmaf, fnpeg.constant_ratio(1.0), 1.0, 2.0, 500.0, prm)
    assert abs(wrong[0] - seen[0]) > 1e3  # the factors move the prediction by km: the check can fail
