"""Synthesis benchmark: our LMI route vs dkpy's LMI synthesizers vs the Riccati route.

Run ``python benchmarks/synthesis_bench.py [--quick] [--repeats N] [--sizes 6,12,24,48] [--timeout S]``.
It writes ``data/benchmarks/synthesis.csv`` and ``synthesis.md`` (machine info, versions,
table, target checks).

Cases: the HDD problem (eq. 12 with Tables 1-2, ``P = fictitious_plant(P_id, P_n)``) and
random mixed-sensitivity (S/KS) generalized plants of growing order (:func:`random_case`).
Methods, each one's controller verified the same way (closed loop ``P.lft(K)`` with the
*original* plant, Hurwitz test, :func:`~dostudy.synthesis.hinfnorm.hinf_norm`):

``lmi``            :func:`dostudy.synthesis.lmi.hinfsyn_lmi`, default (design) mode: gamma
                   minimization, then a design slightly above ``gamma_opt``
``lmi_optimal``    the same with ``mode="optimal"`` (the gamma-minimizing controller itself)
``dkpy_lmi``       ``dkpy.HinfSynLmi().synthesize`` (default Clarabel settings)
``dkpy_bisection`` ``dkpy.HinfSynLmiBisection().synthesize`` (defaults)
``riccati_hinfsyn`` sb10ad's own gamma search (what :func:`control.hinfsyn` does), guarded
``riccati_verified`` :func:`~dostudy.synthesis.riccati.riccati_hinfsyn`, verified bisection

Singular plants (the HDD problem) are regularized for the Riccati methods with
``eps = RICCATI_EPS`` (:func:`~dostudy.synthesis.riccati.regularize`). Every LMI/dkpy call runs in a
forked child with a timeout, its time measured inside the child (fork excluded); the Riccati
methods are guarded by :mod:`dostudy.synthesis.riccati` itself (their time includes its fork).
Failures (exceptions, timeouts, ``None`` results, unstable loops) are recorded as rows.

The entry-point table also has the NSS HDD benchmark's synthesis problem
(:func:`nss_problem`: 16 states, regular) and two of its perturbed plants (:data:`NSS_PERTURBED`),
the random plants of :data:`ENTRY_RANDOM_SIZES` states, the discrete NSS problem at both rates,
``method="lmi"`` on the discrete cases, and dkpy's two synthesizers on the continuous cases.

The entry point :func:`dostudy.synthesis.hinfsyn` has its own section
(:func:`run_entry_point_benchmark`, also run by the full benchmark; ``--entry-point`` runs it
alone): ``method="auto"``, ``"riccati"`` and ``"lmi"`` on the HDD problem (eq. 12, singular) and
its noise-aware version (``Wn = sensor_noise_weight(1e-2, 2e4, 100)``, regular), one untimed
warm-up call and then the median of ``--entry-repeats`` (default 7) calls, each timed in this
process around the whole call (its forked children included). It writes
``data/benchmarks/synthesis_entry.csv`` and ``synthesis_entry.md``.

Discrete-time rows: the same HDD problems at 26.4 kHz (the NSS HDD benchmark's
sample time, 37.88 us) and at 50 kHz (:func:`hdd_discrete`: ``P`` by ZOH, the weights by Tustin
with the prewarping rule of :func:`tustin_weight`), ``method="auto"``, ``"riccati"`` and
``"lmi"``; the best known gamma is the optimum of the same problem mapped to continuous time by
the exact bilinear map (which preserves the H-infinity norm and stability) and solved by the
continuous verified Riccati bisection (:func:`_cayley_reference`).
The fastest controller pole is reported as ``|z|`` and as its equivalent continuous frequency
``|ln z| / dt`` [rad/s].
"""

from __future__ import annotations

import argparse
import csv
import math
import multiprocessing as mp
import os
import platform
import statistics
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from dostudy.errors import InvalidParameterError
from dostudy.lti.discrete import is_schur
from dostudy.lti.hinfnorm import hinf_norm, is_hurwitz

__all__ = ["Case", "hdd_case", "hdd_noise_case", "hdd_discrete", "hdd_discrete_case", "tustin_weight",
           "random_case", "run_benchmark", "run_entry_point_benchmark", "main", "METHODS", "ENTRY_METHODS",
           "DISCRETE_ENTRY_METHODS", "DISCRETE_RATES", "RICCATI_EPS"]

#: Regularization of singular plants for the Riccati methods (the HDD sweep is monotone to 1e-6).
RICCATI_EPS = 1e-5
METHODS = ("lmi", "lmi_optimal", "dkpy_lmi", "dkpy_bisection", "riccati_hinfsyn", "riccati_verified")
OUT_DIR = Path(__file__).resolve().parent.parent / "data" / "benchmarks"
#: The methods of :func:`dostudy.synthesis.hinfsyn` benchmarked by :func:`run_entry_point_benchmark`.
ENTRY_METHODS = ("auto", "riccati", "lmi")
#: Targets of the HDD problem: ``method="auto"`` median time [s] and the best known gamma.
ENTRY_TARGET_TIME = 0.050
BEST_KNOWN_HDD = 3.0858
#: The methods of the discrete rows (``"lmi"``: the route of :mod:`dostudy.synthesis.lmi.discrete`).
DISCRETE_ENTRY_METHODS = ("auto", "riccati", "lmi")
#: The discrete rows: (label, sample time [s]); 37.88 us is the NSS HDD benchmark's (26.4 kHz).
DISCRETE_RATES = (("26k4", 37.88e-6), ("50k", 20e-6))
#: Target of the discrete HDD problem at 26.4 kHz: ``method="auto"`` median time [s].
DISCRETE_TARGET_TIME = 0.5
#: Targets of the NSS problem (16 states): median time [s] of ``"auto"`` and ``"lmi"``.
NSS_TARGET_TIME = {"auto": 0.5, "lmi": 10.0}
#: Targets of the LMI route on the random plants: case -> time limit [s] (None: measured).
LMI_SCALE_TARGETS = {"random48": 60.0, "random64": None}
#: The random plants of the entry-point table (about this many states).
ENTRY_RANDOM_SIZES = (6, 12, 24, 48, 64)
#: The frequencies [Hz] the weights are prewarped at (:func:`tustin_weight`): Table 2's omega_B*
#: (W1: 1 kHz, W2: 7 kHz) and the corner of the sensor-noise weight (20 kHz).
PREWARP_HZ = {"W1": 1.0e3, "W2": 7.0e3, "Wn": 2.0e4}


@dataclass(frozen=True)
class Case:
    """A benchmark problem: partitioned plant ``[w, u] -> [z, y]`` and how it was built."""

    name: str
    P: control.StateSpace
    nmeas: int
    ncon: int
    construction: str


def hdd_case() -> Case:
    """The paper's HDD problem: eq. (12) for ``P = P_id / P_n`` with the Table 2 weights."""
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import fictitious_plant, generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    G = generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2)
    return Case("hdd", G.sys, G.ny, G.nu, "eq. (12), P = fictitious_plant(P_id, P_n), Table 2 weights")


def hdd_noise_case() -> Case:
    """The noise-aware HDD problem: eq. (12) with the sensor-noise weight ``Wn`` (a regular problem)."""
    from dostudy.models import hdd_models, table2_weights
    from dostudy.models.weights import sensor_noise_weight
    from dostudy.synthesis import fictitious_plant, generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    G = generalized_plant(fictitious_plant(m.P_id, m.P_n), W1, W2, Wn=sensor_noise_weight(1e-2, 2e4, 100))
    return Case("hdd_noise", G.sys, G.ny, G.nu,
                "eq. (12) + sensor noise Wn = sensor_noise_weight(1e-2, 2e4, 100): D21 = [0, 1] (regular)")


def tustin_weight(W, dt: float, f_char_hz: float) -> control.TransferFunction:
    """Tustin (bilinear) discretization of a weight, prewarped at its characteristic frequency.

    The rule has one home, :func:`dostudy.models.weights.discretize_weight` (``"prewarped_tustin"``):
    prewarp at ``f_char_hz`` (a weight's Table 2 bandwidth omega_B*, or the corner of the
    sensor-noise weight, :data:`PREWARP_HZ`) when it lies below the Nyquist frequency, else plain
    Tustin.
    """
    from dostudy.models.weights import discretize_weight

    return discretize_weight(W, dt, f_char_hz, rule="prewarped_tustin")


def hdd_discrete(dt: float, noise: bool = False):
    """The discrete HDD problem at sample time ``dt`` [s]: ``(G, Pd, W1d, W2d, Wnd)``.

    ``Pd``: ZOH of ``P = fictitious_plant(P_id, P_n)`` (strictly proper: ``D_p = 0``, so ``D21 = 0``
    without the noise weight, a singular problem); ``W1d``, ``W2d`` (and with ``noise`` the weight
    ``sensor_noise_weight(1e-2, 2e4, 100)``, ``Wnd``; else ``None``) by :func:`tustin_weight`;
    ``G = generalized_plant(Pd, W1d, W2d, Wn=Wnd)`` (eq. 12 in discrete time).
    """
    from dostudy.models import hdd_models, table2_weights
    from dostudy.models.weights import sensor_noise_weight
    from dostudy.synthesis import fictitious_plant, generalized_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    Pd = control.sample_system(fictitious_plant(m.P_id, m.P_n), dt, method="zoh")
    W1d, W2d = tustin_weight(W1, dt, PREWARP_HZ["W1"]), tustin_weight(W2, dt, PREWARP_HZ["W2"])
    Wnd = tustin_weight(sensor_noise_weight(1e-2, 2e4, 100), dt, PREWARP_HZ["Wn"]) if noise else None
    return generalized_plant(Pd, W1d, W2d, Wn=Wnd), Pd, W1d, W2d, Wnd


def hdd_discrete_case(label: str, dt: float, noise: bool = False) -> Case:
    """:func:`hdd_discrete` as a benchmark case named ``hdd_d<label>`` (``hdd_noise_d<label>``)."""
    G = hdd_discrete(dt, noise)[0]
    name = f"hdd{'_noise' if noise else ''}_d{label}"
    prewarp = ", ".join(f"{k} at {v / 1e3:g} kHz" if v < 0.5 / dt else f"{k} not prewarped (above Nyquist)"
                        for k, v in PREWARP_HZ.items() if noise or k != "Wn")
    return Case(name, G.sys, G.ny, G.nu,
                f"discrete eq. (12) at dt = {dt * 1e6:g} us ({1e-3 / dt:.1f} kHz): ZOH P, Tustin weights "
                f"({prewarp})" + ("; + sensor noise Wn (regular)" if noise else "; D21 = 0 (singular)"))


#: The two perturbed NSS plants of the benchmark rows (1-based model numbers of the v2 ``pert_idx``):
#: model 2 = (a, b, c) = (1, 1, 2), the gains of the 3 and 5 kHz modes flipped and mode 3 +20 %;
#: model 17 = (3, 3, 1), every resonance 2-5 % lower and modes 5-7 twice as damped.
NSS_PERTURBED = (2, 17)


def nss_problem(model: int = 1, dt: float | None = None):
    """The NSS HDD benchmark's synthesis problem: eq. (12) for ``P = P_f / P_n`` (v2), Table 2 weights.

    ``model`` is the 1-based perturbed model (1 = the full-order nominal ``P_f``); the fictitious
    plant is of order 12 (the 90 Hz mode of ``P_n`` cancels) and bi-proper (``D_p`` about -1.71,
    a regular problem), 16 states with the weights. With ``dt`` [s]: ``P`` by ZOH and the weights
    by :func:`tustin_weight`, as :func:`hdd_discrete`. The benchmark's 10 us input delay is not part
    of this synthesis problem (it belongs to the sampled-data loop).
    """
    from dostudy.models import table2_weights
    from dostudy.models.nss import nss_plants
    from dostudy.synthesis import fictitious_plant, generalized_plant

    pl = nss_plants(2)
    if not 1 <= model <= len(pl.P_pert):
        raise InvalidParameterError(f"model must be in 1..{len(pl.P_pert)}, got {model}")
    P = fictitious_plant(pl.P_pert[model - 1], pl.P_n)
    W1, W2 = table2_weights()
    if dt is not None:
        P = control.sample_system(P, dt, method="zoh")
        W1, W2 = tustin_weight(W1, dt, PREWARP_HZ["W1"]), tustin_weight(W2, dt, PREWARP_HZ["W2"])
    return generalized_plant(P, W1, W2)


def nss_case(model: int = 1, label: str | None = None, dt: float | None = None) -> Case:
    """:func:`nss_problem` as a case: ``nss`` (model 1), ``nss_m<model>``, discrete ``..._d<label>``."""
    G = nss_problem(model, dt)
    name = "nss" if model == 1 else f"nss_m{model}"
    if dt is not None:
        name += f"_d{label}"
    how = "eq. (12), P = P_f / P_n of the NSS HDD benchmark v2"
    how += ("" if model == 1 else f", perturbed model {model}") + ", Table 2 weights"
    if dt is not None:
        how += f"; discrete at dt = {dt * 1e6:g} us: ZOH P, Tustin weights"
    return Case(name, G.sys, G.ny, G.nu, how)


def random_case(n_states: int, seed: int = 0) -> Case:
    """:func:`dostudy.synthesis.examples.random_mixed_sensitivity` as a case (reproducible): a random
    stable ``m x m`` plant, ``W1 = (s/2 + 0.05) / (s + 5e-4) I``, ``W2 = 0.1 I``, ``control.augw``.
    """
    from dostudy.synthesis.examples import random_mixed_sensitivity

    G = random_mixed_sensitivity(n_states, seed)
    P, m = G.sys, G.ny
    return Case(f"random{P.nstates}", P, m, m,
                f"augw(G, W1, W2): G random stable {m}x{m} order {n_states - m} (seed {seed + n_states}), "
                f"W1 = (s/2+0.05)/(s+5e-4) I, W2 = 0.1 I")


# --------------------------------------------------------------------------------------
# running one method in a guarded child
# --------------------------------------------------------------------------------------
def _mats(K):
    return tuple(np.atleast_2d(np.asarray(M, dtype=float)) for M in (K.A, K.B, K.C, K.D))


def _method_call(method: str, case: Case):
    """Run ``method`` once; return (time [s], K matrices or None, reported gamma, note)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _method_body(method, case)


def _method_body(method: str, case: Case):
    P, ny, nu = case.P, case.nmeas, case.ncon
    t0 = time.perf_counter()
    if method in ("lmi", "lmi_optimal"):
        from dostudy.synthesis.lmi import hinfsyn_lmi

        r = hinfsyn_lmi(P, ny, nu, mode="optimal" if method == "lmi_optimal" else None)
        return time.perf_counter() - t0, _mats(r.K), r.gamma_solver, f"gamma_opt={r.gamma_opt:.6g}"
    if method in ("dkpy_lmi", "dkpy_bisection"):
        import dkpy

        syn = dkpy.HinfSynLmi() if method == "dkpy_lmi" else dkpy.HinfSynLmiBisection()
        K, _N, g, info = syn.synthesize(P, ny, nu)
        dt = time.perf_counter() - t0
        if K is None:
            why = info.get("status") or f"cvxpy result {info.get('result')!r}, status not 'optimal'"
            return dt, None, math.nan, f"dkpy returned None: {why}"
        return dt, _mats(K), float(g), ""
    if method in ("riccati_hinfsyn", "riccati_verified"):
        from dostudy.synthesis.riccati import regularize, riccati_hinfsyn

        D = np.asarray(P.D, dtype=float)
        nw, nz = P.ninputs - nu, P.noutputs - ny
        singular = (np.linalg.matrix_rank(D[nz:, :nw]) < ny) or (np.linalg.matrix_rank(D[:nz, nw:]) < nu)
        Psyn = regularize(P, RICCATI_EPS, ny, nu) if singular else P
        search = "slicot" if method == "riccati_hinfsyn" else "verified"
        r = riccati_hinfsyn(Psyn, ny, nu, search=search)
        note = f"regularized eps={RICCATI_EPS:g}" if singular else ""
        return time.perf_counter() - t0, _mats(r.K), r.gamma_reported, note
    raise InvalidParameterError(f"unknown method {method!r}; choose from {METHODS}")


def _child(conn, method, case):
    try:
        conn.send(("ok", _method_call(method, case)))
    except BaseException as exc:
        conn.send(("err", f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"))
    finally:
        conn.close()


def _guarded(method: str, case: Case, timeout: float):
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, method, case), daemon=True)
    t0 = time.perf_counter()
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout):
            return "err", f"timeout after {timeout:g} s", time.perf_counter() - t0
        try:
            status, payload = parent.recv()
        except EOFError:
            return "err", f"child died (exit code {proc.exitcode})", time.perf_counter() - t0
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        parent.close()
    return status, payload, time.perf_counter() - t0


def _verify(case: Case, Kmats) -> tuple[float, bool]:
    if case.P.dt not in (0, None):  # discrete: K on the plant's dt, stability in the unit circle
        CL = case.P.lft(control.ss(*Kmats, case.P.dt))
        if not is_schur(np.asarray(CL.A, dtype=float)):
            return math.inf, False
        return float(hinf_norm(CL)), True
    K = control.ss(*Kmats)
    CL = case.P.lft(K)
    if not is_hurwitz(np.asarray(CL.A, dtype=float)):
        return math.inf, False
    return float(hinf_norm(CL)), True


def bench_case(case: Case, methods, repeats: int, timeout: float, log=print) -> list[dict]:
    """Benchmark each method on ``case``: median time over ``repeats`` runs, verified gamma."""
    rows = []
    for method in methods:
        times, notes, last = [], [], None
        for _ in range(repeats):
            if method.startswith("riccati"):  # already fork-guarded inside (a daemon child cannot fork)
                try:
                    status, payload = "ok", _method_call(method, case)
                except Exception as exc:
                    status, payload = "err", f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
            else:
                status, payload, _wall = _guarded(method, case, timeout)
            if status != "ok":
                notes.append(payload)
                break
            dt, Kmats, g_rep, note = payload
            times.append(dt)
            last = (Kmats, g_rep, note)
        row = {"case": case.name, "n_states": case.P.nstates, "nw": case.P.ninputs - case.ncon,
               "nu": case.ncon, "nz": case.P.noutputs - case.nmeas, "ny": case.nmeas,
               "method": method, "runs": len(times),
               "median_time_s": statistics.median(times) if times else math.nan,
               "min_time_s": min(times) if times else math.nan,
               "gamma_reported": math.nan, "gamma_verified": math.nan, "stable": False,
               "status": "failed", "note": "; ".join(notes)}
        if last is not None:
            Kmats, g_rep, note = last
            row["gamma_reported"] = g_rep
            row["note"] = "; ".join([note] + notes) if notes else note
            if Kmats is None:
                row["status"] = "no controller"
            else:
                g, stable = _verify(case, Kmats)
                row.update(gamma_verified=g, stable=stable, status="ok" if stable else "unstable",
                           controller_order=Kmats[0].shape[0],
                           fastest_controller_pole=_controller_poles(Kmats))
        rows.append(row)
        log(f"  {case.name:10s} {method:17s} t={row['median_time_s']:9.4f} s  "
            f"gamma_verified={row['gamma_verified']:.6g}  {row['status']} {row['note'][:70]}")
    return rows


def _checks(rows: list[dict], reference: float | None, big: int) -> list[dict]:
    """The targets, one dict per check (PASS/FAIL/n.a.)."""
    by = {(r["case"], r["method"]): r for r in rows}
    cases = sorted({r["case"] for r in rows}, key=lambda c: (c != "hdd", by[(c, "lmi")]["n_states"]))
    out = []

    def add(case, name, ok, detail):
        res = "n.a." if ok is None else ("PASS" if ok else "FAIL")
        out.append({"case": case, "check": name, "result": res, "detail": detail})

    ours = by.get(("hdd", "lmi"))
    if ours is not None:
        if reference is not None and ours["stable"]:
            rel = (ours["gamma_verified"] - reference) / reference
            add("hdd", "gamma within 0.2 % of Riccati reference", abs(rel) <= 2e-3,
                f"{ours['gamma_verified']:.6g} vs {reference:.6g} ({100 * rel:+.3f} %)")
        else:
            add("hdd", "gamma within 0.2 % of Riccati reference", None if reference is None else False,
                "no reference" if reference is None else ours["status"])
        add("hdd", "median time <= 0.5 s", ours["median_time_s"] <= 0.5, f"{ours['median_time_s']:.3f} s")
    for c in cases:
        for ours_m in ("lmi", "lmi_optimal"):
            o = by.get((c, ours_m))
            if o is None:
                continue
            for peer in ("dkpy_lmi", "dkpy_bisection"):
                p = by.get((c, peer))
                name = f"{ours_m} verified gamma <= {peer}"
                if p is None:
                    continue
                if not o["stable"]:
                    add(c, name, False, f"ours {o['status']}")
                elif not p["stable"]:
                    add(c, name, True, f"{peer} {p['status']}")
                else:
                    add(c, name, o["gamma_verified"] <= p["gamma_verified"] * (1 + 1e-6),
                        f"{o['gamma_verified']:.6g} vs {p['gamma_verified']:.6g}")
        o = by[(c, "lmi")]
        p = by.get((c, "dkpy_bisection"))
        if p is not None:
            ok = (o["median_time_s"] < p["median_time_s"]) if p["runs"] else (o["runs"] > 0)
            add(c, "faster than dkpy HinfSynLmiBisection", ok,
                f"{o['median_time_s']:.3f} s vs {p['median_time_s']:.3f} s")
        if o["n_states"] >= big:
            add(c, f"{o['n_states']}-state solve < 60 s", o["runs"] > 0 and o["median_time_s"] < 60,
                f"{o['median_time_s']:.2f} s")
    return out


# --------------------------------------------------------------------------------------
# the entry point hinfsyn(method=...)
# --------------------------------------------------------------------------------------
def _cayley_reference(case: Case) -> tuple[float, str]:
    """The optimum of a discrete case by an independent route: the exact bilinear map to continuous time.

    ``z = (1 + s)/(1 - s)`` applied to ``G(-z)`` (``dostudy.lti.discrete.cayley_to_continuous`` with
    ``infinity=+1``) maps the unit circle onto the imaginary axis and the disc onto the left half
    plane, on every channel: the LFT commutes with it, so the discrete optimum equals the continuous
    optimum of the mapped plant, which is regular here (``D21_c = G21(z = 1)``).  Solved by the
    continuous verified bisection (``sb10ad``, Hamiltonian norm) to rtol 1e-8.
    """
    from dostudy.lti.discrete import cayley_to_continuous
    from dostudy.synthesis.riccati import riccati_hinfsyn

    P = case.P
    n = P.nstates
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    Ac, Bc, Cc, Dc = cayley_to_continuous(A.reshape(n, n), B, C, D, infinity=1)
    r = riccati_hinfsyn(control.ss(Ac, Bc, Cc, Dc), case.nmeas, case.ncon, rtol=1e-8)
    return float(r.gamma), "bilinear map to continuous time + riccati_hinfsyn (sb10ad), rtol 1e-8"


def _entry_reference(case: Case, log) -> tuple[float, str]:
    """Best known verified gamma of ``case``: the Riccati eps sweep (singular) or a fine bisection."""
    from dostudy.synthesis.riccati import riccati_hinfsyn, riccati_reference

    if case.P.dt not in (0, None):
        try:
            return _cayley_reference(case)
        except Exception as exc:  # recorded, the benchmark still runs
            log(f"  reference of {case.name} failed: {type(exc).__name__}: {exc}")
            return math.nan, f"failed: {type(exc).__name__}"

    D = np.asarray(case.P.D, dtype=float)
    nw, nz = case.P.ninputs - case.ncon, case.P.noutputs - case.nmeas
    singular = (np.linalg.matrix_rank(D[nz:, :nw]) < case.nmeas
                or np.linalg.matrix_rank(D[:nz, nw:]) < case.ncon)
    try:
        if singular:
            ref = riccati_reference(case.P, case.nmeas, case.ncon)
            g, _ = _verify(case, _mats(ref.K))
            return g, f"riccati_reference (eps 1e-2..1e-6 x 4 realizations), best at eps={ref.eps:g}"
        r = riccati_hinfsyn(case.P, case.nmeas, case.ncon, rtol=1e-8)
        g, _ = _verify(case, _mats(r.K))
        return g, "riccati_hinfsyn, verified bisection to rtol 1e-8"
    except Exception as exc:  # recorded, the benchmark still runs
        log(f"  reference of {case.name} failed: {type(exc).__name__}: {exc}")
        return math.nan, f"failed: {type(exc).__name__}"


#: A warm-up call slower than this [s] counts as the one timed run (LMI at 48+ states: a minute each).
SLOW_CALL_S = 5.0
#: dkpy's two synthesizers, run on the continuous cases of the entry-point table (a peer).
DKPY_METHODS = ("dkpy_lmi", "dkpy_bisection")


def bench_entry_point(case: Case, repeats: int, timeout: float, log=print,
                      methods=ENTRY_METHODS) -> list[dict]:
    """``hinfsyn(P, method=m)`` for each of ``methods``: a warm-up, then ``repeats`` timed calls.

    A warm-up slower than :data:`SLOW_CALL_S` is the one timed call (``runs = 1``). The plain
    ``hinfsyn_lmi`` call of the "lmi reproduces hinfsyn_lmi" check runs on plants of at most 16
    states only (a second minute-long solve at 48 states would say nothing new).
    """
    from dostudy.synthesis import hinfsyn
    from dostudy.synthesis.lmi import hinfsyn_lmi

    rows = []
    lmi_direct = math.nan
    discrete = case.P.dt not in (0, None)
    if "lmi" in methods and case.P.nstates <= 16:
        try:
            lmi_direct = hinfsyn_lmi(case.P, case.nmeas, case.ncon).gamma if not discrete else math.nan
        except Exception as exc:
            log(f"  hinfsyn_lmi on {case.name} failed: {type(exc).__name__}: {exc}")
    for method in methods:
        times, r, err = [], None, ""
        for k in range(repeats + 1):
            t0 = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    r = hinfsyn(case.P, case.nmeas, case.ncon, method=method, timeout=timeout)
            except Exception as exc:
                err = f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
                break
            elapsed = time.perf_counter() - t0
            if k == 0 and elapsed > SLOW_CALL_S:
                times.append(elapsed)
                break
            if k:  # the first call is the warm-up
                times.append(elapsed)
        row = {"case": case.name, "n_states": case.P.nstates, "method": method, "runs": len(times),
               "median_time_s": statistics.median(times) if times else math.nan,
               "min_time_s": min(times) if times else math.nan, "route": "", "epsilon": None,
               "gamma_reported": math.nan, "gamma_verified": math.nan, "gamma_recheck": math.nan,
               "resolution": math.nan, "fastest_controller_pole": math.nan,
               "fastest_controller_pole_z": math.nan,
               "dt": float(case.P.dt) if discrete else 0.0, "spectral_radius": math.nan, "stable": False,
               "lmi_direct_gamma": lmi_direct, "skipped": "", "status": "failed" if err else "ok",
               "note": err}
        if r is not None and not err:
            g2, stable = _verify(case, _mats(r.K))  # the benchmark's own check (python-control's lft)
            row.update(route=r.route, epsilon=r.epsilon, gamma_reported=r.gamma,
                       gamma_verified=r.verified_gamma, gamma_recheck=g2, stable=stable,
                       resolution=r.resolution,
                       fastest_controller_pole=r.fastest_controller_pole,
                       fastest_controller_pole_z=r.fastest_controller_pole_z,
                       spectral_radius=r.spectral_radius,
                       skipped="; ".join(f"{rt}: {why[:70]}" for rt, why in r.skipped),
                       route_times="; ".join(f"{rt} {1e3 * t:.1f} ms" for rt, t in r.times))
        rows.append(row)
        zpole = f" |z|={row['fastest_controller_pole_z']:.3g}" if discrete else ""
        log(f"  {case.name:10s} hinfsyn {method:8s} route={row['route']:20s} "
            f"t={1e3 * row['median_time_s']:8.1f} ms  gamma_verified={row['gamma_verified']:.7g}  "
            f"pole={row['fastest_controller_pole']:.3g}{zpole} {err[:60]}")
    return rows


def _controller_poles(Kmats) -> float:
    A = Kmats[0]
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


def bench_dkpy(case: Case, repeats: int, timeout: float, log=print) -> list[dict]:
    """dkpy's two synthesizers on ``case`` (guarded, :func:`bench_case`), as rows of the entry-point table."""
    out = []
    for r in bench_case(case, DKPY_METHODS, repeats, timeout, log):
        row = {"case": case.name, "n_states": case.P.nstates, "method": r["method"], "runs": r["runs"],
               "median_time_s": r["median_time_s"], "min_time_s": r["min_time_s"], "route": "dkpy",
               "epsilon": None, "gamma_reported": r["gamma_reported"], "gamma_verified": r["gamma_verified"],
               "gamma_recheck": r["gamma_verified"], "resolution": math.nan,
               "fastest_controller_pole": r.get("fastest_controller_pole", math.nan),
               "fastest_controller_pole_z": math.nan, "dt": 0.0, "spectral_radius": math.nan,
               "stable": r["stable"], "lmi_direct_gamma": math.nan, "skipped": "",
               "status": r["status"], "note": r["note"]}
        if r["status"] not in ("ok", "unstable"):
            row["route"] = ""
        out.append(row)
    return out


def _entry_checks(rows: list[dict]) -> list[dict]:
    by = {(r["case"], r["method"]): r for r in rows}
    out = []

    def add(case, name, ok, detail):
        res = "n.a." if ok is None else ("PASS" if ok else "FAIL")
        out.append({"case": case, "check": name, "result": res, "detail": detail})

    a = by.get(("hdd", "auto"))
    if a is not None:
        add("hdd", f"auto median time <= {1e3 * ENTRY_TARGET_TIME:.0f} ms",
            a["median_time_s"] <= ENTRY_TARGET_TIME, f"{1e3 * a['median_time_s']:.1f} ms")
        rel = (a["gamma_verified"] - BEST_KNOWN_HDD) / BEST_KNOWN_HDD
        add("hdd", f"auto verified gamma within 0.1 % of {BEST_KNOWN_HDD}", a["stable"] and abs(rel) <= 1e-3,
            f"{a['gamma_verified']:.7g} ({100 * rel:+.4f} %)")
    n = by.get(("hdd_noise", "auto"))
    if n is not None:
        add("hdd_noise", "auto takes the plain Riccati route (regular problem)", n["route"] == "riccati",
            n["route"] or n["note"])
    for case in ("hdd_d26k4", "hdd_noise_d26k4"):
        d = by.get((case, "auto"))
        if d is not None:
            add(case, f"auto median time <= {DISCRETE_TARGET_TIME:g} s, verified", d["stable"] and
                d["median_time_s"] <= DISCRETE_TARGET_TIME, f"{1e3 * d['median_time_s']:.1f} ms, "
                f"verified gamma {d['gamma_verified']:.7g}")
    for case in [c for c in dict.fromkeys(r["case"] for r in rows) if c.startswith("nss")]:
        ric = by.get((case, "riccati"))
        g_ric = ric["gamma_verified"] if ric is not None and ric["stable"] else math.nan
        limits = (("auto", NSS_TARGET_TIME["auto"]), ("lmi", NSS_TARGET_TIME["lmi"]))
        if "_d" in case and not case.endswith("_d26k4"):
            limits = ()  # the targets name 26.4 kHz; the 50 kHz rows are measured only
        for method, limit in limits:
            r = by.get((case, method))
            if r is None:
                continue
            add(case, f"{method}: median time <= {limit:g} s", r["stable"] and r["median_time_s"] <= limit,
                f"{r['median_time_s']:.3f} s" if r["runs"] else r["note"][:80])
            if method != "riccati" and math.isfinite(g_ric) and r["stable"]:
                rel = (r["gamma_verified"] - g_ric) / g_ric
                add(case, f"{method}: verified gamma within 0.1 % of the Riccati route's", abs(rel) <= 1e-3,
                    f"{r['gamma_verified']:.7g} vs {g_ric:.7g} ({100 * rel:+.4f} %)")
    for (case, method), r in by.items():
        if case.startswith("hdd") and case.endswith("_d26k4") and method == "lmi":
            add(case, "lmi: median time <= 10 s, verified", r["stable"] and r["median_time_s"] <= 10,
                f"{r['median_time_s']:.2f} s" if r["runs"] else r["note"][:80])
    for case, limit in LMI_SCALE_TARGETS.items():
        r = by.get((case, "lmi"))
        if r is not None:
            ok = None if limit is None else (r["stable"] and r["median_time_s"] < limit)
            add(case, "lmi: " + ("measured" if limit is None else f"< {limit:g} s"), ok,
                f"{r['median_time_s']:.1f} s, verified gamma {r['gamma_verified']:.7g}" if r["runs"]
                else r["note"][:80])
    # never slower than dkpy on a case both solve, never a worse verified gamma
    for (case, method), r in by.items():
        if method not in DKPY_METHODS or not r["stable"]:
            continue
        for ours in ("auto", "lmi"):
            o = by.get((case, ours))
            if o is None or not o["stable"]:
                continue
            add(case, f"{ours} faster than {method}", o["median_time_s"] <= r["median_time_s"],
                f"{o['median_time_s']:.3f} s vs {r['median_time_s']:.3f} s")
            add(case, f"{ours} verified gamma <= {method}'s",
                o["gamma_verified"] <= r["gamma_verified"] * (1 + 1e-6),
                f"{o['gamma_verified']:.7g} vs {r['gamma_verified']:.7g}")
    for (case, method), r in by.items():
        if r["dt"] and math.isfinite(r.get("best_gamma", math.nan)):
            rel = (r["gamma_verified"] - r["best_gamma"]) / r["best_gamma"]
            add(case, f"{method}: verified gamma within 0.1 % of the bilinear-map reference",
                abs(rel) <= 1e-3, f"{r['gamma_verified']:.7g} ({100 * rel:+.4f} %)")
    for (case, method), r in by.items():
        if method in DKPY_METHODS:
            continue
        if method == "lmi" and not r["dt"] and r["n_states"] <= 16:
            d = r["lmi_direct_gamma"]
            ok = None if not math.isfinite(d) else abs(r["gamma_verified"] - d) <= 1e-9 * d
            add(case, "lmi reproduces hinfsyn_lmi's gamma", ok, f"{r['gamma_verified']:.10g} vs {d:.10g}")
        add(case, f"{method}: certified (stable, recheck <= reported gamma (1 + 1e-5))",
            r["stable"] and r["gamma_recheck"] <= r["gamma_reported"] * (1 + 1e-5),
            f"recheck {r['gamma_recheck']:.7g}, reported {r['gamma_reported']:.7g}")
    return out


def run_entry_point_benchmark(repeats: int = 7, timeout: float = 180.0, out_dir: Path | None = OUT_DIR,
                              log=None, random_sizes=ENTRY_RANDOM_SIZES, dkpy: bool = True,
                              dkpy_timeout: float = 120.0):
    """The :func:`~dostudy.synthesis.hinfsyn` rows: ``(rows, checks, info)``, written to ``out_dir``.

    Continuous HDD and noise-aware HDD (methods :data:`ENTRY_METHODS`), then their discrete versions
    at :data:`DISCRETE_RATES` (methods :data:`DISCRETE_ENTRY_METHODS`).
    """
    if log is None:
        def log(msg):
            print(msg, flush=True)
    t_all = time.perf_counter()
    rows, refs = [], {}
    cases = [(hdd_case(), ENTRY_METHODS), (hdd_noise_case(), ENTRY_METHODS), (nss_case(), ENTRY_METHODS)]
    cases += [(nss_case(m), ENTRY_METHODS) for m in NSS_PERTURBED]
    cases += [(random_case(n), ENTRY_METHODS) for n in random_sizes]
    cases += [(hdd_discrete_case(label, dt, noise), DISCRETE_ENTRY_METHODS)
              for label, dt in DISCRETE_RATES for noise in (False, True)]
    cases += [(nss_case(1, label, dt), DISCRETE_ENTRY_METHODS) for label, dt in DISCRETE_RATES]
    for case, methods in cases:
        g_ref, how = _entry_reference(case, log)
        refs[case.name] = (g_ref, how, case.construction)
        log(f"case {case.name}: {case.P.nstates} states; best known {g_ref:.7g} ({how})")
        case_rows = bench_entry_point(case, repeats, timeout, log, methods)
        if case.P.dt in (0, None) and dkpy:
            big = case.P.nstates > 16
            case_rows += bench_dkpy(case, 1 if big else 3, dkpy_timeout if big else timeout, log)
        best = min([g_ref] + [r["gamma_verified"] for r in case_rows if r["stable"]], default=math.nan)
        for r in case_rows:
            r["best_gamma"] = best
            r["gap"] = (r["gamma_verified"] - best) / best if r["stable"] else math.nan
        rows += case_rows
    checks = _entry_checks(rows)
    info = machine_info()
    info["wall_time_s"] = time.perf_counter() - t_all
    info["load_average"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    info["repeats"] = repeats
    info["references"] = refs
    if out_dir is not None:
        _write_entry(rows, checks, info, Path(out_dir))
    return rows, checks, info


_ENTRY_COLS = ("case", "n_states", "dt", "method", "route", "runs", "median_time_s", "min_time_s",
               "gamma_reported", "gamma_verified", "gamma_recheck", "best_gamma", "gap",
               "fastest_controller_pole", "fastest_controller_pole_z", "spectral_radius", "epsilon",
               "resolution", "stable", "lmi_direct_gamma", "route_times", "skipped", "status", "note")


def _write_entry(rows, checks, info, out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / "synthesis_entry.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(_ENTRY_COLS)
        for r in rows:
            w.writerow([_fmt(r.get(k)) for k in _ENTRY_COLS])
    lines = ["# Synthesis benchmark: the entry point `hinfsyn(method=...)`", "",
             "Written by `python benchmarks/synthesis_bench.py --entry-point` (also part of the full run). "
             f"One untimed warm-up call, then the median of {info['repeats']} calls, each timed around "
             "the whole call in the benchmark process (the forked solver children included). `verified "
             "gamma` is `hinfsyn`'s certificate (closed loop of the original plant rebuilt, `hinf_norm`); "
             "the CSV's `gamma_recheck` is the benchmark's own (python-control's `lft`). `gap`: relative to "
             "the best verified gamma of the case (its rows and the best known reference).", "",
             "## Machine", ""]
    for k in ("python", "platform", "cpu_count", "OPENBLAS_NUM_THREADS", "numpy", "scipy", "control",
              "slycot", "cvxpy", "clarabel"):
        lines.append(f"- {k}: {info[k]}")
    lines += [f"- whole run: {info['wall_time_s']:.1f} s",
              f"- load average (1, 5, 15 min) at the end of the run: {info['load_average']}", "",
              "## Cases and best known gamma", ""]
    for name, (g, how, construction) in info["references"].items():
        lines.append(f"- `{name}`: {construction}; best known {_fmt(g)} ({how})")
    lines += ["", "## Results", "",
              "Discrete cases (`_d26k4`: dt = 37.88 us, 26.4 kHz; `_d50k`: 20 us): the fastest controller "
              "pole is the pole `z` of largest equivalent continuous frequency `|ln z| / dt`, given with its "
              "`|z|`. `lmi` on plants above 16 states is the structured backend (`LmiOptions.backend` "
              "`\"auto\"`), Clarabel below. dkpy's `HinfSynLmi` and `HinfSynLmiBisection` (default settings) "
              "run on the continuous cases, guarded by a timeout (3 runs, 1 above 16 states); their pole is "
              "the largest `|pole|` of the controller. A call slower than "
              f"{SLOW_CALL_S:g} s is timed once (runs = 1).",
              "",
              "| case | method | route | median time [ms] | verified gamma | gap to best "
              "| fastest controller pole [rad/s] | its \\|z\\| | eps | resolution |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = "nan" if not math.isfinite(r.get("gap", math.nan)) else f"{100 * r['gap']:+.4f} %"
        zpole = f"{r['fastest_controller_pole_z']:.3g}" if r["dt"] else ""
        lines.append(f"| {r['case']} | {r['method']} | {r['route'] or r['status']} "
                     f"| {1e3 * r['median_time_s']:.1f} | {_fmt(r['gamma_verified'])} | {gap} "
                     f"| {r['fastest_controller_pole']:.3g} | {zpole} "
                     f"| {_fmt(r['epsilon'])} | {r['resolution']:.1g} |")
    lines += ["", "Routes skipped (the `skipped` record of each result):", ""]
    for r in rows:
        lines.append(f"- {r['case']} / {r['method']}: {r['skipped'] or r['note']}")
    lines += ["", "## Target checks", "", "| case | check | result | detail |", "|---|---|---|---|"]
    lines += [f"| {c['case']} | {c['check']} | {c['result']} | {c['detail']} |" for c in checks]
    (out_dir / "synthesis_entry.md").write_text("\n".join(lines) + "\n")


def machine_info() -> dict:
    """Platform, CPU count, BLAS threads and package versions."""
    import importlib.metadata as md

    info = {"python": platform.python_version(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "unset")}
    for pkg in ("numpy", "scipy", "control", "slycot", "cvxpy", "clarabel", "dkpy"):
        try:
            info[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            info[pkg] = "not installed"
    return info


def run_benchmark(sizes=(6, 12, 24, 48), repeats: int = 3, big_repeats: int = 1, timeout: float = 180.0,
                  methods=METHODS, seed: int = 0, out_dir: Path | None = OUT_DIR, log=None):
    """Run all cases; return ``(rows, checks, info)`` and write CSV/Markdown if ``out_dir``."""
    if log is None:
        def log(msg):
            print(msg, flush=True)
    t_all = time.perf_counter()
    cases = [hdd_case()] + [random_case(n, seed) for n in sizes]
    reference = None
    try:
        from dostudy.synthesis.riccati import riccati_reference

        reference = riccati_reference(hdd_case().P, 1, 1).gamma
        log(f"HDD Riccati reference gamma = {reference:.6g}")
    except Exception as exc:  # recorded, the benchmark still runs
        log(f"HDD Riccati reference failed: {type(exc).__name__}: {exc}")
    rows = []
    for case in cases:
        rep = repeats if case.P.nstates <= 12 else big_repeats
        log(f"case {case.name}: {case.P.nstates} states, {rep} repeat(s); {case.construction}")
        rows += bench_case(case, methods, rep, timeout, log)
    checks = _checks(rows, reference, big=max(sizes) if sizes else 48)
    info = machine_info()
    info["reference_gamma_hdd"] = reference
    info["wall_time_s"] = time.perf_counter() - t_all
    info["constructions"] = {c.name: c.construction for c in cases}
    if out_dir is not None:
        _write(rows, checks, info, Path(out_dir))
    run_entry_point_benchmark(timeout=timeout, out_dir=out_dir, log=log)
    return rows, checks, info


_COLS = ("case", "n_states", "nw", "nu", "nz", "ny", "method", "runs", "median_time_s", "min_time_s",
         "gamma_reported", "gamma_verified", "stable", "status", "controller_order", "note")


def _fmt(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return "" if v is None else str(v)


def _write(rows, checks, info, out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    checks_by = {}
    for c in checks:
        checks_by.setdefault(c["case"], []).append(c)
    with open(out_dir / "synthesis.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(_COLS) + ["checks"])
        for r in rows:
            chk = ""
            if r["method"] in ("lmi", "lmi_optimal"):
                mine = [c for c in checks_by.get(r["case"], [])
                        if c["check"].startswith(r["method"] + " ") or not c["check"].startswith("lmi")]
                chk = "; ".join(f"{c['check']}: {c['result']}" for c in mine)
            w.writerow([_fmt(r.get(k)) for k in _COLS] + [chk])
    lines = ["# Synthesis benchmark", "",
             "Written by `python benchmarks/synthesis_bench.py` (see `benchmarks/README.md`). "
             "Times are medians of the",
             "runs column, measured inside a forked child (fork excluded); `gamma_verified` is the",
             "H-infinity norm of `P.lft(K)` recomputed with `dostudy.synthesis.hinfnorm.hinf_norm` on the",
             "original plant (inf if unstable).", "", "## Machine", ""]
    for k in ("python", "platform", "processor", "cpu_count", "OPENBLAS_NUM_THREADS", "numpy", "scipy",
              "control", "slycot", "cvxpy", "clarabel", "dkpy"):
        lines.append(f"- {k}: {info[k]}")
    lines += [f"- whole run: {info['wall_time_s']:.1f} s",
              f"- HDD Riccati reference gamma: {_fmt(info['reference_gamma_hdd'])}", "", "## Cases", ""]
    lines += [f"- `{k}`: {v}" for k, v in info["constructions"].items()]
    lines += ["", "## Results", "",
              "| case | n | method | runs | median time [s] | gamma reported | gamma verified | stable "
              "| status |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['n_states']} | {r['method']} | {r['runs']} "
                     f"| {_fmt(r['median_time_s'])} | {_fmt(r['gamma_reported'])} "
                     f"| {_fmt(r['gamma_verified'])} | {r['stable']} | {r['status']} {r['note'][:60]} |")
    lines += ["", "## Target checks (our `hinfsyn_lmi`)", "", "| case | check | result | detail |",
              "|---|---|---|---|"]
    lines += [f"| {c['case']} | {c['check']} | {c['result']} | {c['detail']} |" for c in checks]
    (out_dir / "synthesis.md").write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python benchmarks/synthesis_bench.py", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--quick", action="store_true", help="sizes 6,12, one run each, no file output")
    ap.add_argument("--repeats", type=int, default=3, help="runs per method for cases of <= 12 states")
    ap.add_argument("--big-repeats", type=int, default=1, help="runs per method for larger cases")
    ap.add_argument("--sizes", default="6,12,24,48", help="comma-separated state counts of the random cases")
    ap.add_argument("--timeout", type=float, default=180.0, help="time limit of one method call [s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(OUT_DIR), help="output directory")
    ap.add_argument("--entry-point", action="store_true",
                    help="only the hinfsyn(method=...) rows (HDD, noise-aware HDD; continuous and discrete)")
    ap.add_argument("--entry-repeats", type=int, default=7,
                    help="timed calls per hinfsyn method (after a warm-up)")
    ap.add_argument("--entry-sizes", default=",".join(map(str, ENTRY_RANDOM_SIZES)),
                    help="state counts of the random cases of the entry-point table ('' for none)")
    ap.add_argument("--no-dkpy", action="store_true", help="entry-point table without dkpy's rows")
    a = ap.parse_args(argv)
    if a.repeats < 1 or a.big_repeats < 1 or a.timeout <= 0:
        ap.error("--repeats, --big-repeats must be >= 1 and --timeout > 0")
    try:
        sizes = tuple(int(x) for x in a.sizes.split(",") if x.strip())
    except ValueError:
        ap.error(f"--sizes must be comma-separated integers, got {a.sizes!r}")
    if a.entry_point:
        if a.entry_repeats < 5:
            ap.error("--entry-repeats must be >= 5 (medians over at least 5 runs)")
        try:
            esizes = tuple(int(x) for x in a.entry_sizes.split(",") if x.strip())
        except ValueError:
            ap.error(f"--entry-sizes must be comma-separated integers, got {a.entry_sizes!r}")
        _rows, checks, info = run_entry_point_benchmark(repeats=a.entry_repeats, timeout=a.timeout,
                                                        out_dir=None if a.quick else Path(a.out),
                                                        random_sizes=esizes, dkpy=not a.no_dkpy)
        print("\ncheck results:")
        for c in checks:
            print(f"  {c['result']:4s} {c['case']:10s} {c['check']}: {c['detail']}")
        print(f"whole run {info['wall_time_s']:.1f} s")
        return 0
    if a.quick:
        sizes, a.repeats, a.big_repeats = (6, 12), 1, 1
    rows, checks, info = run_benchmark(sizes=sizes, repeats=a.repeats, big_repeats=a.big_repeats,
                                       timeout=a.timeout, seed=a.seed,
                                       out_dir=None if a.quick else Path(a.out))
    print("\ncheck results:")
    for c in checks:
        print(f"  {c['result']:4s} {c['case']:10s} {c['check']}: {c['detail']}")
    print(f"whole run {info['wall_time_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
