"""What a campaign disperses and how each run's values reach the kernels.

Every run draws one uniform number per dimension: first one per configured
dispersion of :data:`entryguide.config.model.DISPERSED` (Table 2's four factors first, so the
paper's draws never change when others are added), then one for the atmosphere's
shape (when ``[atmosphere.perturbation]`` is on) and one for the accelerometer noise
(when ``[sensors]`` has noise).  A uniform draw becomes a value by the inverse CDF of
its distribution (true truncation for truncnormal).  The atmosphere and noise draws
become 53-bit seeds: the Gauss-Markov process or the profile index, and the noise
stream, are then deterministic functions of the run's draws (which is also what makes
them valid inputs of a variance-based sensitivity analysis).

Every value applied to a run is a column of the draws table (and of runs.parquet);
:func:`run_parameters` turns rows of that table into the kernels' parameter vectors.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from entryguide.config.design import dimensions
from entryguide.config.model import DISPERSED, NAVIGATION_DRAWS, AtmospherePerturbation, Config, Sensors
from entryguide.config.profiles import Profiles, read_profiles

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd  # loaded by the functions that make or read tables: checking a configuration needs none

SEED_SCALE = float(2**53)  # a uniform draw u in (0, 1) gives the seed floor(u 2^53)
ATMOSPHERE_SEED = "atmosphere_seed"
ATMOSPHERE_PROFILE = "atmosphere_profile"
NOISE_SEED = "noise_seed"


@dataclass(frozen=True)
class DispersionModel:
    """The per-run random models of a campaign besides its dispersed values (the kernels' side)."""

    atmosphere: AtmospherePerturbation = AtmospherePerturbation()
    sensors: Sensors = Sensors()
    #: the profiles model's resampled profiles, read once where the campaign starts and sent
    #: with the chunks (workers need not see the file)
    profiles: "Profiles | None" = field(default=None, compare=False, repr=False)

    @staticmethod
    def of(config: Config) -> "DispersionModel":
        atm = config.atmosphere
        profiles = read_profiles(atm.file) if atm.model == "profiles" else None
        return DispersionModel(atm, config.sensors, profiles)

    @property
    def noisy(self) -> bool:
        return self.sensors.noisy


@dataclass(frozen=True)
class RunInputs:
    """What a chunk of runs needs besides the set-up: their draws and the campaign's random models.

    ``draws`` is a draws table (:func:`sample_draws`) or its rows as a numpy record array (what a chunk
    carries to its worker): either is read column by column as it is (:func:`run_parameters`).  Slicing
    (``inputs[a:b]``) takes rows of the draws, so campaign code can treat it like a table.
    """

    draws: "pd.DataFrame | np.ndarray"
    model: DispersionModel = DispersionModel()

    def __getitem__(self, rows: slice) -> "RunInputs":
        return RunInputs(self.draws.iloc[rows] if hasattr(self.draws, "iloc") else self.draws[rows], self.model)

    def __len__(self) -> int:
        return len(self.draws)


# ---------------------------------------------------------------- sampling ----

def _scipy_stats():
    """scipy.stats, for the designs and inverse CDFs that need it."""
    import scipy.stats  # lazy: 0.5 s that a single flight and a random, uniform campaign do without

    return scipy.stats


def unit_draws(mc, n_dims: int) -> tuple[np.ndarray, np.ndarray]:
    """Uniform draws in (0, 1), (runs, n_dims), and the per-run seed column.

    random: run i draws from its own stream ``SeedSequence(seed, spawn_key=(i,))`` (its
    64-bit seed is the ``seed`` column), so a run's draws depend on nothing else; lhs and
    sobol: one scrambled design from the root seed; saltelli: SALib's Saltelli design of
    N (D + 2) rows for first-order and total Sobol indices (runs = N (D + 2)).
    """
    runs, seed = mc.runs, mc.seed
    if mc.sampling == "saltelli":
        from SALib.sample import sobol as saltelli  # lazy: SALib loads scipy.stats (0.5 s); only saltelli needs it

        problem = {"num_vars": n_dims, "names": [f"x{j}" for j in range(n_dims)], "bounds": [[0.0, 1.0]] * n_dims}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # SALib's notes on N and on the design's convergence
            u = saltelli.sample(problem, runs // (n_dims + 2), calc_second_order=False, scramble=True, seed=seed)
        seeds = np.full(runs, seed, dtype=np.uint64)
    elif mc.sampling == "random":
        seeds = np.empty(runs, dtype=np.uint64)
        u = np.empty((runs, n_dims))
        for i in range(runs):
            run_seed = np.random.SeedSequence(seed, spawn_key=(i,)).generate_state(1, np.uint64)[0]
            seeds[i] = run_seed
            u[i] = np.random.default_rng(run_seed).random(n_dims)
    else:
        qmc = _scipy_stats().qmc
        rng = np.random.default_rng(seed)
        if mc.sampling == "lhs":
            u = qmc.LatinHypercube(d=n_dims, rng=rng).random(runs)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # balance warning for n not a power of 2
                u = qmc.Sobol(d=n_dims, scramble=True, rng=rng).random(runs)
        seeds = np.full(runs, seed, dtype=np.uint64)
    tiny = np.finfo(float).tiny
    return np.clip(u, tiny, 1.0 - np.finfo(float).eps), seeds


def values_from_unit(u: np.ndarray, d, unit: str = "pct", kind: str = "factor") -> np.ndarray:
    """Inverse-CDF transform of uniform draws to values (true truncation).

    ``kind`` "factor": 1 + deviation/100 from a deviation in %; "offset": the value in ``unit``.
    """
    low, high, mean, sigma = (getattr(d, f"{k}_{unit}") for k in ("low", "high", "mean", "sigma"))
    if d.distribution == "uniform":
        value = low + u * (high - low)
    elif d.distribution == "normal":
        value = _scipy_stats().norm.ppf(u, loc=mean, scale=sigma)
    else:
        a = (low - mean) / sigma
        b = (high - mean) / sigma
        value = _scipy_stats().truncnorm.ppf(u, a, b, loc=mean, scale=sigma)
    return 1.0 + value / 100.0 if kind == "factor" else value


def seeds_from_unit(u: np.ndarray) -> np.ndarray:
    """53-bit seeds from uniform draws (deterministic, distinct for distinct draws)."""
    return np.floor(np.asarray(u) * SEED_SCALE).astype(np.uint64)


def sample_draws(config: Config) -> pd.DataFrame:
    """The campaign's draws: run, seed and one column per applied value (the same for every law: paired)."""
    import pandas as pd  # lazy: pandas (0.3 s), not for a single flight (this module is in its imports)

    dims = dimensions(config)
    u, seeds = unit_draws(config.montecarlo, len(dims))
    df = pd.DataFrame({"run": np.arange(config.montecarlo.runs, dtype=np.int64), "seed": seeds})
    by_name = {d.name: d for d in DISPERSED}
    navigation = {d.name: d for d in NAVIGATION_DRAWS}
    for j, name in enumerate(dims):
        if name == "atmosphere":
            if config.atmosphere.model == "gauss-markov":
                df[ATMOSPHERE_SEED] = seeds_from_unit(u[:, j])
            else:
                n_profiles = read_profiles(config.atmosphere.file).ratios.shape[1]
                df[ATMOSPHERE_PROFILE] = np.minimum((u[:, j] * n_profiles).astype(np.int64), n_profiles - 1)
        elif name == "noise":
            df[NOISE_SEED] = seeds_from_unit(u[:, j])
        elif name in navigation:
            draw = navigation[name]  # normal, its scale the 3-sigma
            df[draw.column] = _scipy_stats().norm.ppf(u[:, j]) * getattr(config.setup.navigation, draw.scale) / 3.0
        else:
            spec = by_name[name]
            df[spec.column] = values_from_unit(u[:, j], config.dispersions[name], spec.unit, spec.kind)
    return df


def draw_columns(draws: pd.DataFrame) -> list[str]:
    """The columns of a draws table that carry applied values (not run and seed)."""
    known = {d.column for d in DISPERSED} | {d.column for d in NAVIGATION_DRAWS} | {ATMOSPHERE_SEED,
                                                                                 ATMOSPHERE_PROFILE, NOISE_SEED}
    return [c for c in draws.columns if c in known]


# ------------------------------------------------------------- atmosphere ----

def gauss_markov_profile(seed: int, perturbation: AtmospherePerturbation) -> tuple[float, float, np.ndarray]:
    """q(h) = 1 + delta(h) on a uniform grid from 0 km: (h0 m, dh m, q), delta first-order Gauss-Markov in h.

    delta(0) ~ N(0, s^2), delta(h + dh) = phi delta(h) + s sqrt(1 - phi^2) w, phi = exp(-dh / L),
    w ~ N(0, 1): stationary with standard deviation s and autocorrelation exp(-|dh|/L).
    delta is kept above -0.9 so that the density stays positive.
    """
    sigma = perturbation.sigma_pct / 100.0
    dh_km = perturbation.grid_km
    n = int(math.floor(perturbation.top_km / dh_km)) + 1
    phi = math.exp(-dh_km / perturbation.correlation_km)
    w = np.random.default_rng(int(seed)).standard_normal(n)
    delta = np.empty(n)
    delta[0] = sigma * w[0]
    innovation = sigma * math.sqrt(1.0 - phi * phi)
    for i in range(1, n):
        delta[i] = phi * delta[i - 1] + innovation * w[i]
    return 0.0, dh_km * 1e3, 1.0 + np.maximum(delta, -0.9)


# ---------------------------------------------------------- to the kernels ----


