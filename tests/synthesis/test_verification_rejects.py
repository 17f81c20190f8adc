"""The verification paths must reject bad controllers (issue: a disabled check went unnoticed).

Each test hands a route a controller it must refuse and expects the typed verification error:
a monkeypatched reconstruction, a perturbed controller, a bound below the achievable norm, a
failed Theorem 1 check, and the same for the Riccati route.
"""

import dataclasses

import control
import numpy as np
import pytest

from dostudy.errors import RiccatiError, RiccatiVerificationError, VerificationError
from dostudy.synthesis import design as design_module
from dostudy.synthesis.design import Theorem1Check, design_q
from dostudy.synthesis.lmi import LmiOptions, hinfsyn_lmi
from dostudy.synthesis.lmi import ladder as ladder_module
from dostudy.synthesis.lmi.stages import verify
from tests.scopes import MODULE


def _scaled(K: control.StateSpace, factor: float) -> control.StateSpace:
    return control.ss(K.A, K.B, factor * np.asarray(K.C), factor * np.asarray(K.D))


@pytest.fixture(scope=MODULE)
def hdd_lmi(hdd_plant):
    return hinfsyn_lmi(hdd_plant)


def test_lmi_rejects_a_corrupted_reconstruction(hdd_plant, monkeypatch):
    # every attempt of the ladder reconstructs a controller with 10x its gain: none may pass
    real = ladder_module.reconstruct

    def corrupted(S, solution, G):
        rec = real(S, solution, G)
        return dataclasses.replace(rec, K=_scaled(rec.K, 10.0))

    monkeypatch.setattr(ladder_module, "reconstruct", corrupted)
    with pytest.raises(VerificationError, match="not Hurwitz|exceeds the solver bound"):
        hinfsyn_lmi(hdd_plant)


def test_lmi_rejects_a_slightly_worse_controller(hdd_plant, hdd_lmi, monkeypatch):
    # a 20 % gain error: near gamma_opt it raises the norm above the design bound, at 0.8 % above
    # it destabilizes the loop; either way no level may pass
    real = ladder_module.reconstruct

    def detuned(S, solution, G):
        rec = real(S, solution, G)
        return dataclasses.replace(rec, K=_scaled(rec.K, 1.2))

    monkeypatch.setattr(ladder_module, "reconstruct", detuned)
    # a ladder of four levels (0.1 % .. 0.8 %): the first may end in solver_error on one kernel
    # (Sandybridge), the last one solves on every kernel, so the last failure is the verification's
    with pytest.raises(VerificationError, match="no verified controller"):
        hinfsyn_lmi(hdd_plant, options=LmiOptions(max_suboptimality=1e-2))


def test_verify_rejects_a_bound_below_the_achieved_norm(hdd_plant, hdd_lmi):
    opts = LmiOptions(verify_rtol=0.0).resolve(hdd_plant)
    ok = verify(hdd_plant, hdd_lmi.K, hdd_lmi.gamma * (1 + 1e-9), opts)
    assert ok.passed
    with pytest.raises(VerificationError, match="exceeds the solver bound"):
        verify(hdd_plant, hdd_lmi.K, hdd_lmi.gamma * (1 - 1e-6), opts)


def _with_unstable_mode(K: control.StateSpace, rate: float) -> control.StateSpace:
    """``K`` with one more state, ``x' = rate x`` (rate > 0), that no input reaches: the closed
    loop of any plant keeps that eigenvalue (whatever LMI point ``K`` is)."""
    n, nu, ny = K.nstates, K.noutputs, K.ninputs
    A = np.block([[np.asarray(K.A), np.zeros((n, 1))], [np.zeros((1, n)), np.array([[rate]])]])
    B = np.vstack([np.asarray(K.B), np.zeros((1, ny))])
    C = np.hstack([np.asarray(K.C), np.ones((nu, 1))])
    return control.ss(A, B, C, np.asarray(K.D))


def test_verify_rejects_a_destabilizing_controller(hdd_plant, hdd_lmi):
    # a sign-flipped controller destabilized the loop on the default kernel only (under Sandybridge
    # the flipped LMI point gave a stable loop of norm 197): the unstable mode is built in instead
    opts = LmiOptions().resolve(hdd_plant)
    assert verify(hdd_plant, hdd_lmi.K, hdd_lmi.gamma, opts).passed
    with pytest.raises(VerificationError, match="not Hurwitz"):
        verify(hdd_plant, _with_unstable_mode(hdd_lmi.K, 1.0), hdd_lmi.gamma, opts)


def test_design_q_rejects_a_failed_theorem1_check(monkeypatch):
    from dostudy.models import hdd_models, table2_weights

    m = hdd_models()
    W1, W2 = table2_weights()

    def unstable(P, Q):
        return Theorem1Check(poles=np.array([1.0 + 0j]), spectral_abscissa=1.0, stable=False)

    monkeypatch.setattr(design_module, "theorem1_check", unstable)
    with pytest.raises(VerificationError, match="Theorem 1 check failed"):
        design_q(m.P_id, m.P_n, W1, W2)


# ---------------------------------------------------------------- Riccati route
slycot = pytest.importorskip("slycot")
riccati = pytest.importorskip("dostudy.synthesis.riccati")


@pytest.fixture(scope=MODULE)
def regularized_hdd(hdd_plant):
    return riccati.regularize(hdd_plant, 1e-4)


def test_riccati_accepts_its_verified_controller(regularized_hdd):
    r = riccati.riccati_hinfsyn(regularized_hdd, 1, 1, freq_scale=1e-2)
    assert r.stable and r.gamma <= r.gamma_reported * (1 + 1e-3)


def test_riccati_rejects_a_corrupted_controller(regularized_hdd, monkeypatch):
    real = riccati.run_guarded

    def corrupted(args, timeout):
        res = real(args, timeout)
        A, B, C, D = res["K"]
        return dict(res, K=(A, B, 10.0 * C, 10.0 * D))

    monkeypatch.setattr(riccati, "run_guarded", corrupted)
    with pytest.raises(RiccatiVerificationError):
        riccati.riccati_hinfsyn(regularized_hdd, 1, 1, freq_scale=1e-2)


def test_riccati_rejects_a_norm_above_its_level(regularized_hdd, monkeypatch):
    real = riccati.run_guarded

    def detuned(args, timeout):
        res = real(args, timeout)
        A, B, C, D = res["K"]
        return dict(res, K=(A, B, 1.2 * C, 1.2 * D))

    monkeypatch.setattr(riccati, "run_guarded", detuned)
    with pytest.raises(RiccatiVerificationError, match="exceeds the accepted level"):
        riccati.riccati_hinfsyn(regularized_hdd, 1, 1, freq_scale=1e-2)


def test_riccati_verification_error_is_both_types():
    assert issubclass(RiccatiVerificationError, RiccatiError)
    assert issubclass(RiccatiVerificationError, VerificationError)
