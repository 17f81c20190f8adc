"""The LMI route against dkpy on the HDD problem built independently of our constructors.

Usage (from the repository root, alone on the machine, one BLAS thread)::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/realization_bench.py [--repeats N]

Three builds of the paper's eq. (12) problem (Table 2 weights, ``P = P_id / P_n``), the same
synthesis problem in other coordinates:

* ``hdd``: :func:`dostudy.synthesis.generalized_plant` of :func:`~dostudy.synthesis.fictitious_plant`
  (the project's own construction);
* ``hdd_handbuilt``: eq. (12) written out from the transfer-function coefficients of ``P``, ``W1``
  and ``W2`` in observable canonical form (``scipy.signal.tf2ss``), blocks stacked by hand;
* ``hdd_transformed``: ``hdd`` under a random orthogonal x diagonal (6 decades) x permutation
  similarity with the control and measurement signals scaled (seed 0).

Methods: ``lmi`` (``hinfsyn_lmi`` default), ``dkpy_bisection`` and ``dkpy_lmi`` (the peer, in the
same run), and ``hinfsyn(method="auto")``. Each call runs in a forked child (the
``synthesis_bench.bench_case`` harness); the verified gamma is the H-infinity norm of the
rebuilt loop on the case's own plant. The best known gamma is the verified Riccati reference of
the ``hdd`` build. Writes ``data/benchmarks/realization.{csv,md}``.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from pathlib import Path

import control
import numpy as np
import scipy.signal

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.synthesis_bench import Case, bench_case, machine_info  # noqa: E402

OUT_DIR = ROOT / "data" / "benchmarks"
METHODS = ("lmi", "dkpy_bisection", "dkpy_lmi")
#: The ratio target: the LMI route's median time below dkpy's bisection's.
SPEED_TARGET = 1.0
#: Its accuracy target: verified gamma at most 0.1 % over the best known.
ACCURACY_TARGET = 1e-3


def _ocf(tf: control.TransferFunction):
    """Observable canonical form of a SISO transfer function, from its coefficients alone."""
    num = np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den[0][0], dtype=float)
    A, B, C, D = scipy.signal.tf2ss(num, den)
    # tf2ss gives the controllable form; its transpose is the observable one
    return A.T, C.T, B.T, D


def handbuilt_hdd() -> control.StateSpace:
    """Eq. (12) stacked by hand: inputs ``[w, u]``, outputs ``[z1, z2, y]``,
    ``z1 = W1 (w - u)``, ``z2 = -W2 u``, ``y = P (w - u) + u``."""
    from dostudy.models import hdd_models, table2_weights
    from dostudy.synthesis import fictitious_plant

    m = hdd_models()
    W1, W2 = table2_weights()
    P = control.tf(fictitious_plant(m.P_id, m.P_n))
    blocks = [_ocf(control.tf(x)) for x in (P, W1, W2)]
    (Ap, Bp, Cp, Dp), (A1, B1, C1, D1), (A2, B2, C2, D2) = blocks
    n = [b[0].shape[0] for b in blocks]
    A = scipy.linalg.block_diag(Ap, A1, A2)
    Bw = np.vstack([Bp, B1, np.zeros((n[2], 1))])
    Bu = np.vstack([-Bp, -B1, B2])
    Cz1 = np.hstack([np.zeros((1, n[0])), C1, np.zeros((1, n[2]))])
    Cz2 = np.hstack([np.zeros((1, n[0] + n[1])), -C2])
    Cy = np.hstack([Cp, np.zeros((1, n[1] + n[2]))])
    d1, d2, dp = float(D1[0, 0]), float(D2[0, 0]), float(Dp[0, 0])
    D = np.array([[d1, -d1], [0.0, -d2], [dp, 1.0 - dp]])
    return control.ss(A, np.hstack([Bw, Bu]), np.vstack([Cz1, Cz2, Cy]), D)


def transformed(sys: control.StateSpace, seed: int = 0) -> control.StateSpace:
    """``sys`` (inputs ``[w, u]``, outputs ``[z1, z2, y]``) in random coordinates, ``u`` and ``y`` scaled."""
    rng = np.random.default_rng(seed)
    A, B, C, D = (np.array(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    T = (Q * 10.0 ** rng.uniform(-3, 3, n))[:, rng.permutation(n)]
    Ti = np.linalg.inv(T)
    su, sy = 10.0 ** rng.uniform(-1, 1, 2)
    A, B, C = Ti @ A @ T, Ti @ B, C @ T
    B[:, -1] *= su
    D[:, -1] *= su
    C[-1, :] *= sy
    D[-1, :] *= sy
    return control.ss(A, B, C, D)


def cases() -> list[Case]:
    from benchmarks.synthesis_bench import hdd_case

    own = hdd_case()
    return [own,
            Case("hdd_handbuilt", handbuilt_hdd(), 1, 1,
                 "eq. (12) stacked by hand from the coefficients of P, W1, W2 (observable canonical form)"),
            Case("hdd_transformed", transformed(own.P), 1, 1,
                 "hdd under a random similarity (orthogonal x diagonal over 6 decades x permutation), "
                 "u, y scaled")]


def _auto_row(case: Case, repeats: int) -> dict:
    from dostudy.synthesis.hinfsyn import hinfsyn

    times, r = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = hinfsyn(case.P, case.nmeas, case.ncon, method="auto")
        times.append(time.perf_counter() - t0)
    return {"case": case.name, "method": "auto", "runs": repeats, "median_time_s": statistics.median(times),
            "gamma_verified": float(r.verified_gamma), "stable": True, "status": "ok",
            "note": f"route {r.route}, gap to its lower bound {r.gap:+.2e}"}


def run(repeats: int, timeout: float) -> tuple[list[dict], float, dict]:
    from dostudy.synthesis.riccati import riccati_reference

    t0 = time.perf_counter()
    all_cases = cases()
    best = riccati_reference(all_cases[0].P, 1, 1).gamma
    rows = []
    for case in all_cases:
        bench_case(case, ["lmi"], 1, timeout, log=lambda *_: None)  # warm-up (imports, caches)
        rows += bench_case(case, METHODS, repeats, timeout)
        rows.append(_auto_row(case, repeats))
    for row in rows:
        g = row.get("gamma_verified", math.nan)
        row["gap_to_best"] = g / best - 1.0 if math.isfinite(g) else math.nan
    info = machine_info()
    info["whole run"] = f"{time.perf_counter() - t0:.1f} s"
    return rows, best, info


def write(rows: list[dict], best: float, info: dict, out_dir: Path = OUT_DIR) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    fields = ["case", "method", "runs", "median_time_s", "gamma_verified", "gap_to_best", "status", "note"]
    with open(out_dir / "realization.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    by = {(r["case"], r["method"]): r for r in rows}
    lines = ["# The LMI route on independently built HDD problems",
             "",
             "Written by `benchmarks/realization_bench.py` (see its docstring). Medians of the `runs`",
             "column, each call in a forked child; verified gamma: the H-infinity norm of the rebuilt loop.",
             f"Best known gamma: {best:.6g} (verified Riccati reference of the `hdd` build).",
             "", "## Machine", ""]
    lines += [f"- {k}: {v}" for k, v in info.items()]
    lines += ["", "## Results", "",
              "| case | method | runs | median time [s] | verified gamma | over best | status | note |",
              "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = r.get("gap_to_best", math.nan)
        lines.append(f"| {r['case']} | {r['method']} | {r['runs']} | {r['median_time_s']:.3f} | "
                     f"{r.get('gamma_verified', math.nan):.6g} | "
                     f"{'-' if not math.isfinite(gap) else f'{100 * gap:+.3f} %'} | {r['status']} | "
                     f"{str(r.get('note', ''))[:80]} |")
    lines += ["", "## Targets", "",
              "| case | LMI over best <= 0.1 % | LMI time / dkpy bisection time < 1 |", "|---|---|---|"]
    for c in dict.fromkeys(r["case"] for r in rows):
        lmi, dk = by.get((c, "lmi")), by.get((c, "dkpy_bisection"))
        acc = lmi["gap_to_best"] if lmi else math.nan
        ratio = lmi["median_time_s"] / dk["median_time_s"] if lmi and dk and dk["runs"] else math.nan
        acc_ok = "PASS" if acc <= ACCURACY_TARGET else "FAIL"
        rat_ok = "PASS" if ratio < SPEED_TARGET else "FAIL"
        acc_s = "n.a." if not math.isfinite(acc) else f"{100 * acc:+.3f} % ({acc_ok})"
        rat_s = "n.a." if not math.isfinite(ratio) else f"{ratio:.2f} ({rat_ok})"
        lines.append(f"| {c} | {acc_s} | {rat_s} |")
    (out_dir / "realization.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out_dir / 'realization.csv'} and {out_dir / 'realization.md'}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--out", default=str(OUT_DIR))
    a = ap.parse_args(argv)
    rows, best, info = run(a.repeats, a.timeout)
    write(rows, best, info, Path(a.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
