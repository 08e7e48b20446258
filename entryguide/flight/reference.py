"""Design and tabulation of the reference drag profile D*(t).

The paper takes its profile from a paper we do not have, so it is designed
here: the nominal vehicle flies a bank linear in speed,
sigma(v) = sigma_hi + (sigma_lo - sigma_hi) (v0 - v)/(v0 - vf), and the two
bank values are found with scipy so that it reaches the terminal altitude and
downrange of Table 1 at V_f.  Along that trajectory the table holds
D* (Eq. 6b), dD*/dt = p (Eq. 13) and d2D*/dt2 = f + g0 cos(sigma) (Eq. 14),
evaluated from the nominal states (exact for the nominal plant, where the
uncertainty terms vanish), not by differencing samples.

The design is an optimisation (tens of flights); a designed reference is kept on disk
beside the compiled kernels and read back on the next call with the same set-up
(:func:`stored_path`: keyed by everything that defines it), bit for bit the same.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tempfile
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numba
import numpy as np
import scipy  # its version only: numba imports it itself (scipy.optimize loads in design_bank_profile)

from entryguide import _jit
from entryguide.config.model import Actuator, DeployBox, Factors, Guidance, Lateral, Setup
from entryguide.core import designer
from entryguide.core import layout as ly
from entryguide.core.atmosphere import gravity
from entryguide.core.drag import control_gain_g0, drag_accel_f
from entryguide.core.loop_plain import loop_for
from entryguide.errors import ConfigError
from entryguide.flight.vectors import initial_state, parameter_vector
from entryguide.plugin.law import Law, Param
from entryguide.plugin.registry import LawParameters, LawSpec

#: the reference designer's own law: the bank linear in speed of :mod:`entryguide.core.designer` (not registered:
#: the framework's, flown by the design and by what re-flies the reference, never by a user)
DESIGNER = LawSpec.of(Law(
    name="linear-bank",
    label="bank linear in speed",
    source="reference design (entryguide.flight.reference)",
    command=designer.command,
    feedback=False,
    configurable=False,
    parameters=(
        Param("v_high_ms", 6750.0, 0.0, 1e5, "m/s", "speed of bank_at_v_high_deg"),
        Param("v_low_ms", 503.0, 0.0, 1e5, "m/s", "speed of bank_at_v_low_deg"),
        Param("bank_at_v_high_deg", 0.0, 0.0, 180.0, "deg", "bank at v_high", si=math.pi / 180.0),
        Param("bank_at_v_low_deg", 0.0, 0.0, 180.0, "deg", "bank at v_low", si=math.pi / 180.0),
    ),
))
assert tuple(p.name for p in DESIGNER.law.parameters) == designer.PARAMETER_NAMES  # the kernel's slot order


@dataclass(frozen=True)
class Reference:
    """A tabulated reference: uniform grid ``t_s = k dt_s``; SI arrays."""

    dt_s: float
    table: np.ndarray  #: (n, N_REF): D* m/s^2, dD*/dt m/s^3, d2D*/dt2 m/s^4, cos(bank)
    bank_high_deg: float  #: designed linear profile, bank at V0, deg
    bank_low_deg: float  #: bank at V_f, deg
    downrange_error_km: float  #: terminal miss of the designed nominal flight, km
    altitude_error_km: float  #: km
    t_final_s: float

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.table.shape[0]) * self.dt_s

    def to_frame(self):
        """The profile and its bank history as a DataFrame (units in column names)."""
        import pandas as pd  # lazy: pandas (0.3 s), not for a single flight (this module is in its imports)

        return pd.DataFrame(
            {
                "t_s": self.time_s,
                "drag_ref_ms2": self.table[:, ly.REF_DRAG],
                "drag_rate_ref_ms3": self.table[:, ly.REF_DRAG_RATE],
                "drag_accel_ref_ms4": self.table[:, ly.REF_DRAG_ACCEL],
                "bank_deg": np.degrees(np.arccos(np.clip(self.table[:, ly.REF_COS_BANK], -1.0, 1.0))),
            }
        )


_DUMMY_REF = np.zeros((2, ly.N_REF))
_NO_TABLE = np.zeros((1, 1))
REFERENCE_TOLERANCE_KM = 0.010  # the designed nominal flight must hit h_f and s_f within 10 m


class ReferenceDesignError(ConfigError):
    """The configuration admits no reference trajectory (a configuration error, exit code 2)."""





def _linear_prm(setup: Setup, bank_high_deg: float, bank_low_deg: float, dt: float,
                v_low_ms: float | None = None) -> np.ndarray:
    e = setup.entry
    profile = DESIGNER.parameters(
        v_high_ms=e.speed_kms * 1e3,
        v_low_ms=v_low_ms or setup.targets.speed_final_ms,
        bank_at_v_high_deg=bank_high_deg,
        bank_at_v_low_deg=bank_low_deg,
    )
    return parameter_vector(setup, DESIGNER, Factors(), profile, ref_dt=dt)


def _fly_linear(setup: Setup, bank_high_deg: float, bank_low_deg: float, dt: float, record: bool,
                v_low_ms: float | None = None, loop=None):
    prm = _linear_prm(setup, bank_high_deg, bank_low_deg, dt, v_low_ms)
    out = np.zeros(ly.N_OUT)
    n_max = int(setup.targets.time_limit_s / dt) + 4 if record else 0
    traj = np.zeros((n_max, ly.N_RECORD))
    build, law_arg = loop or loop_for(prm[None, :], DESIGNER.law)
    n = build.fly(initial_state(setup), prm, law_arg, _DUMMY_REF, _NO_TABLE, dt, 1 if record else 0, traj, out)
    return prm, out, traj[:n]


def design_loop(setup: Setup):
    """(loop build, law argument) of core/loop_plain.loop_for that fly the design of ``setup``.

    A design flies no feature of the loop, so either build flies it alike (bit for bit); with a feature
    on, the full loop, which the set-up's runs need anyway, spares a cold start the linear-bank build's compile.
    """
    return loop_for(_linear_prm(setup, 0.0, 0.0, 1.0)[None, :], DESIGNER.law)


def terminal_errors_km(setup: Setup, out: np.ndarray) -> tuple[float, float]:
    """(downrange error, altitude error) of a result vector against Table 1, km."""
    s_km = out[ly.O_Y0 + ly.Y_S] / 1e3
    h_km = out[ly.O_Y0 + ly.Y_R] / 1e3 - setup.planet.radius_km
    return s_km - setup.targets.downrange_km, h_km - setup.targets.altitude_final_km


def design_bank_profile(setup: Setup, dt: float, loop=None) -> tuple[float, float, float, float]:
    """Solve for the linear bank profile hitting Table 1's terminal h and s (flown by ``loop``, a loop build).

    Returns (bank_high_deg, bank_low_deg, downrange_error_km, altitude_error_km).
    """

    def residual(x):
        _, out, _ = _fly_linear(setup, x[0], x[1], dt, record=False, loop=loop)
        if out[ly.O_STATUS] != ly.STATUS_OK:
            return np.array([1e3, 1e3])
        return np.array(terminal_errors_km(setup, out))

    from scipy.optimize import least_squares  # lazy: 0.2 s that a stored design (a warm start) does without

    best = None
    for guess in ((60.0, 60.0), (90.0, 30.0), (30.0, 90.0)):
        sol = least_squares(residual, guess, bounds=([0.0, 0.0], [180.0, 180.0]), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
        if np.max(np.abs(sol.fun)) < 1e-4:
            break
    return float(best.x[0]), float(best.x[1]), float(best.fun[0]), float(best.fun[1])


def tabulate(setup: Setup, traj: np.ndarray, prm: np.ndarray) -> np.ndarray:
    """D*, dD*/dt, d2D*/dt2 and cos(bank) at the recorded nominal states (Eq. 6b, 13, 14)."""
    table = np.empty((traj.shape[0], ly.N_REF))
    hs = prm[ly.P_HS]
    for k in range(traj.shape[0]):
        r = traj[k, 1 + ly.Y_R]
        v = traj[k, 1 + ly.Y_V]
        gam = traj[k, 1 + ly.Y_GAMMA]
        drag = traj[k, ly.R_AUX0 + ly.A_DRAG]
        lift = traj[k, ly.R_AUX0 + ly.A_LIFT]
        cos_bank = traj[k, ly.R_AUX0 + ly.A_COS_BANK]
        g = gravity(r, prm[ly.P_MU])
        table[k, ly.REF_DRAG] = drag
        table[k, ly.REF_DRAG_RATE] = traj[k, ly.R_AUX0 + ly.A_DRAG_RATE]
        table[k, ly.REF_DRAG_ACCEL] = drag_accel_f(drag, v, gam, r, g, hs) + control_gain_g0(
            drag, lift, v, gam, g, hs
        ) * cos_bank
        table[k, ly.REF_COS_BANK] = cos_bank
    return table


def reference_setup(setup: Setup) -> Setup:
    """The part of ``setup`` the reference depends on: planet, vehicle, entry, targets and the step.

    The reference is the nominal longitudinal flight of the ideal loop, flown open loop:
    the laws, the observer, the safeguards, a guidance cycle, the actuator and reversals
    do not change it, so every loop and every law variant of a set-up tracks the same D*(t).
    Nor does the parachute trigger: the reference is designed to Table 1's end, V_f (the velocity trigger, the
    default deploy box), whichever trigger the runs fly; and it reads the true state (no navigation).
    """
    base = Setup()
    targets = replace(setup.targets, deploy=DeployBox())
    return replace(base, planet=setup.planet, vehicle=setup.vehicle, entry=setup.entry, targets=targets,
                   numerics=replace(base.numerics, step_s=setup.numerics.step_s))


def build_reference(setup: Setup) -> Reference:
    """The reference of ``setup``: read from the store when it was designed before, else designed (and stored)."""
    return _build_reference_cached(reference_setup(setup), design_loop(setup))


@lru_cache(maxsize=8)
def _build_reference_cached(setup: Setup, loop=None) -> Reference:
    """The reference of ``setup`` (a :func:`reference_setup`), designed (if not stored) by the loop build ``loop``."""
    key = design_key(setup)
    path = stored_path(key)
    ref = read_stored(path, key, setup)
    if ref is None:
        ref = design(setup, loop)
        write_stored(path, key, ref)
    return ref


def design(setup: Setup, loop=None) -> Reference:
    """Design the bank profile and tabulate the reference on a grid of half the RK4 step (the store unread).

    ``loop``: (loop build, law argument) that fly the design (:func:`design_loop`; default: picked per flight).
    """
    ref_dt = 0.5 * setup.numerics.step_s
    hi, lo, _, _ = design_bank_profile(setup, ref_dt, loop)
    _, out, _ = _fly_linear(setup, hi, lo, ref_dt, record=False, loop=loop)
    # the table continues the same flight (same bank law) below V_f, down to V_f/2 or the
    # ground, so that vehicles slower than nominal still have a reference to track
    extended = replace(setup, targets=replace(setup.targets, speed_final_ms=0.5 * setup.targets.speed_final_ms))
    if out[ly.O_STATUS] != ly.STATUS_OK or not np.all(np.isfinite(terminal_errors_km(setup, out))):
        status = ly.STATUS_NAMES[int(out[ly.O_STATUS])]
        raise ReferenceDesignError(
            "reference", f"no bank profile flies the nominal vehicle to V_f (best try ends '{status}' at "
            f"t = {out[ly.O_T_FINAL]:.1f} s); check [entry], [targets], [vehicle] and [planet]")
    prm, _, traj = _fly_linear(extended, hi, lo, ref_dt, record=True, v_low_ms=setup.targets.speed_final_ms,
                               loop=loop)
    # the last recorded row is the located terminal point, off the uniform grid
    grid = traj[:-1]
    de, ae = terminal_errors_km(setup, out)
    if max(abs(de), abs(ae)) > REFERENCE_TOLERANCE_KM or traj.shape[0] < 3:
        raise ReferenceDesignError(
            "reference", f"no linear-in-speed bank profile in [0, 180] deg reaches the targets within "
            f"{REFERENCE_TOLERANCE_KM * 1e3:g} m (best miss: downrange {de:+.3f} km, altitude {ae:+.3f} km); "
            "check [entry], [targets], [vehicle] and [planet]")
    return Reference(ref_dt, tabulate(setup, grid, prm), hi, lo, de, ae, float(out[ly.O_T_FINAL]))


# ------------------------------------------------------ the stored designs ----
# A design is a pure function of the reference set-up, the kernels that fly it, the Python code that
# builds their arrays and runs the optimiser, and the optimiser's version: the key hashes all of them.

#: the Python side of a design, beside the kernels (whose sources, the designer's profile included, the kernel
#: cache key covers): the designer, and the code that builds its arrays
DESIGN_SOURCES = ("flight/reference.py", "config/model.py", "plugin/registry.py")
#: the stored scalars, in order
STORED_SCALARS = ("dt_s", "bank_high_deg", "bank_low_deg", "downrange_error_km", "altitude_error_km", "t_final_s")


def design_key(setup: Setup) -> str:
    """SHA-256 (hex) of everything that defines the design of ``setup`` (a :func:`reference_setup`): the plant,
    the vehicle, the entry and the targets, the step, the designer and its kernels; not the laws (an installed
    or edited law changes no reference)."""
    designing = {name: dataclasses.asdict(getattr(setup, name)) for name in ("planet", "vehicle", "entry", "targets")}
    designing["step_s"] = setup.numerics.step_s
    h = hashlib.sha256()
    h.update(json.dumps(designing, sort_keys=True, default=repr).encode())
    h.update(f"\0{_jit.cache_key()}\0scipy {scipy.__version__}\0jit {not numba.config.DISABLE_JIT}".encode())
    for name in DESIGN_SOURCES:
        h.update(b"\0" + (_jit.PACKAGE_DIR / name).read_bytes())
    return h.hexdigest()


def stored_path(key: str) -> Path:
    """Where the design of ``key`` is kept: ``references/`` in the compiled-kernel cache folder."""
    return _jit.cache_dir() / "references" / f"{key[:32]}.npz"


def read_stored(path: Path, key: str, setup: Setup) -> Reference | None:
    """The stored design at ``path`` if it is whole and is the design of ``key``; None otherwise (never raises)."""
    try:
        with np.load(path, allow_pickle=False) as f:
            stored_key, table, scalars = str(f["key"]), f["table"], f["scalars"]
    except Exception:  # missing, unreadable or damaged: designed again
        return None
    if (stored_key != key or table.dtype != np.float64 or table.ndim != 2 or table.shape[0] < 2
            or table.shape[1] != ly.N_REF or not np.all(np.isfinite(table))
            or scalars.dtype != np.float64 or scalars.shape != (len(STORED_SCALARS),)
            or not np.all(np.isfinite(scalars)) or scalars[0] != 0.5 * setup.numerics.step_s
            or max(abs(scalars[3]), abs(scalars[4])) > REFERENCE_TOLERANCE_KM):
        return None
    dt, hi, lo, de, ae, tf = (float(x) for x in scalars)
    return Reference(dt, np.ascontiguousarray(table), hi, lo, de, ae, tf)


def write_stored(path: Path, key: str, ref: Reference) -> None:
    """Keep ``ref`` at ``path`` (written to a temporary name and renamed); nothing when it cannot be written."""
    scalars = np.array([getattr(ref, name) for name in STORED_SCALARS], dtype=np.float64)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem + ".", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), table=ref.table, scalars=scalars)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass  # no writable cache folder: the next call designs again
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def reference_final_bank_deg(setup: Setup) -> float:
    """The bank of the reference trajectory at V_f, deg (a law's derived default, e.g. fnpeg's sigma_f).

    The reference is designed for the nominal vehicle without guidance cycle, actuator,
    reversals or law parameters; designing it for the set-up stripped of them lets every
    variant of one set-up share a single design.
    """
    bare = replace(setup, guidance=Guidance(), actuator=Actuator(), lateral=Lateral(), laws=LawParameters())
    return build_reference(bare).bank_low_deg
