"""Tests of dostudy.studies.sweep: one sweep helper over the serial, process and dask executors.

The claim under test is that the executor does not change the result: the same cases give
bit-identical floats, in case order, whichever executor ran them and whatever order they
finished in.  The sweep evaluates library numerics (H-infinity norms of continuous and sampled
second-order plants and the stationary variance of the sampled output) so that a worker that
imported a different library, or ran the cases out of order, would show.
"""

import math
import sys
import time
from pathlib import Path

import control
import numpy as np
import pandas as pd
import pytest

from dostudy.errors import InvalidParameterError, OptionalDependencyError
from dostudy.lti import hinf_norm
from dostudy.lti.sampling import zoh_with_delay
from dostudy.studies.hdd.measures import stationary_variance
from dostudy.studies.sweep import sweep
from dostudy.validation import check_positive

FS_HZ = 26_400.0  # [Hz]


def plant_numbers(f_hz: float, zeta: float, delay_samples: float = 0.0) -> dict:
    """Norms of ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (``wn = 2 pi f_hz``) and of its ZOH model at FS_HZ."""
    zeta = check_positive("zeta", zeta)
    wn = 2 * math.pi * f_hz
    P = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    peak, w_peak = hinf_norm(P, return_frequency=True)
    return {
        "f_hz": f_hz,
        "zeta": zeta,
        "hinf": peak,
        "peak_hz": w_peak / (2 * math.pi),
        "hinf_sampled": hinf_norm(zoh_with_delay(P, 1.0 / FS_HZ, delay_samples / FS_HZ)),
        "variance": stationary_variance(P, FS_HZ),
    }


def sleep_then_return(index: int, seconds: float, wait_for: str = "", create: str = "") -> tuple[int, float]:
    """Return ``(index, seconds)`` after sleeping ``seconds`` [s] (cases that take different times).

    ``wait_for``: first wait (at most 30 s) until that file exists; ``create``: create that file
    when done.  With two workers, a first case that waits for a file the last case creates
    finishes last, whatever the start-up times of the workers.
    """
    deadline = time.monotonic() + 30.0
    while wait_for and not Path(wait_for).exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(seconds)
    if create:
        Path(create).touch()
    return index, seconds


CASES = [
    {"f_hz": f, "zeta": z, "delay_samples": d}
    for f, z, d in [(800.0, 0.3, 0.0), (2500.0, 0.05, 0.5), (5900.0, 0.02, 1.0), (9000.0, 0.1, 0.264)]
]
# cases of different durations [s], the first the slowest
SLEEPS = [{"index": i, "seconds": s} for i, s in enumerate((0.6, 0.05, 0.3, 0.0, 0.1))]


@pytest.fixture(scope="module")
def serial_frame():
    return sweep(plant_numbers, CASES, executor="serial")


def assert_identical(frame, reference):
    """Same columns, same index, and every float bit for bit."""
    pd.testing.assert_frame_equal(frame, reference, check_exact=True)
    assert (frame.to_numpy() == reference.to_numpy()).all()


def test_serial_frame_has_the_cases_in_order(serial_frame):
    assert list(serial_frame.columns) == ["f_hz", "zeta", "hinf", "peak_hz", "hinf_sampled", "variance"]
    assert serial_frame["f_hz"].tolist() == [c["f_hz"] for c in CASES]
    assert isinstance(serial_frame.index, pd.RangeIndex)
    # the numbers are the library's (and differ between the cases): 1 / (2 zeta sqrt(1 - zeta^2))
    zeta = serial_frame["zeta"].to_numpy()
    np.testing.assert_allclose(serial_frame["hinf"], 1 / (2 * zeta * np.sqrt(1 - zeta**2)), rtol=1e-5)
    assert serial_frame["hinf_sampled"].nunique() == len(CASES)


def test_process_executor_gives_identical_results(serial_frame):
    # the default executor is "process": two spawned workers, each importing the library
    assert_identical(sweep(plant_numbers, CASES, max_workers=2), serial_frame)


def test_process_executor_keeps_case_order_when_cases_finish_out_of_order(tmp_path):
    flag = str(tmp_path / "last case done")
    cases = [{**SLEEPS[0], "wait_for": flag}, *SLEEPS[1:-1], {**SLEEPS[-1], "create": flag}]
    finished = []
    results = sweep(
        sleep_then_return, cases, executor="process", max_workers=2,
        progress=lambda done, total, name: finished.append(name),
    )
    assert results == [(c["index"], c["seconds"]) for c in SLEEPS]
    assert sorted(finished) == [f"case {i}" for i in range(len(SLEEPS))]
    assert finished[-1] == "case 0"  # the first case finished last


def test_named_cases_index_the_frame_and_name_the_failure():
    cases = {f"{c['f_hz']:.0f} Hz": c for c in CASES}
    frame = sweep(plant_numbers, cases, executor="serial")
    assert frame.index.tolist() == list(cases) and frame.index.name == "case"
    bad = dict(cases, **{"negative damping": {"f_hz": 100.0, "zeta": -0.1}})
    for executor in ("serial", "process"):
        with pytest.raises(InvalidParameterError, match="zeta must be > 0") as info:
            sweep(plant_numbers, bad, executor=executor, max_workers=2)
        assert any("in sweep case 'negative damping'" in note for note in info.value.__notes__)
        assert any("zeta=-0.1" in note for note in info.value.__notes__)


def test_progress_counts_every_case():
    calls = []
    sweep(sleep_then_return, SLEEPS[1:], executor="serial", progress=lambda *a: calls.append(a))
    assert calls == [(i + 1, 4, f"case {i}") for i in range(4)]


def test_as_frame_and_empty_sweeps():
    assert sweep(plant_numbers, [], executor="serial") == []
    rows = sweep(plant_numbers, CASES[:2], executor="serial", as_frame=False)
    assert isinstance(rows, list) and rows[1]["f_hz"] == 2500.0
    frame = sweep(sleep_then_return, SLEEPS[3:], executor="serial", as_frame=True)
    assert frame.shape == (2, 2)


def test_bad_arguments_raise_typed_errors():
    with pytest.raises(InvalidParameterError, match="executor must be one of"):
        sweep(plant_numbers, CASES, executor="threads")
    with pytest.raises(InvalidParameterError, match="scheduler_address"):
        sweep(plant_numbers, CASES, executor="process", scheduler_address="tcp://127.0.0.1:8786")
    with pytest.raises(InvalidParameterError, match="max_workers must be >= 1"):
        sweep(plant_numbers, CASES, max_workers=0)
    with pytest.raises(InvalidParameterError, match="cannot be pickled"):
        sweep(lambda f_hz, zeta, delay_samples: f_hz, CASES, executor="process")
    with pytest.raises(InvalidParameterError, match="cases must be a sequence"):
        sweep(plant_numbers, "f_hz=800", executor="serial")
    with pytest.raises(InvalidParameterError, match="must be a dict of keyword arguments"):
        sweep(plant_numbers, [(800.0, 0.3)], executor="serial")


def test_a_function_of_an_interactive_session_is_refused_for_processes(monkeypatch):
    def typed_in_a_notebook(f_hz, zeta, delay_samples):
        return f_hz

    typed_in_a_notebook.__module__ = "__main__"
    monkeypatch.delattr(sys.modules["__main__"], "__file__", raising=False)  # as in a notebook kernel
    with pytest.raises(InvalidParameterError, match="interactive session"):
        sweep(typed_in_a_notebook, CASES, executor="process")
    assert sweep(typed_in_a_notebook, CASES, executor="serial") == [c["f_hz"] for c in CASES]


def test_missing_dask_raises_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import of it now fails
    with pytest.raises(OptionalDependencyError, match=r"pip install dostudy\[dask\]"):
        sweep(plant_numbers, CASES, executor="dask")


def test_dask_local_cluster_gives_identical_results(serial_frame):
    pytest.importorskip("dask.distributed")
    assert_identical(sweep(plant_numbers, CASES, executor="dask", max_workers=2), serial_frame)


def test_dask_scheduler_address_keeps_order_and_names_the_failure(serial_frame):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert_identical(sweep(plant_numbers, CASES, scheduler_address=address), serial_frame)
        assert sweep(sleep_then_return, SLEEPS, scheduler_address=address) == [
            (c["index"], c["seconds"]) for c in SLEEPS
        ]
        bad = [*CASES, {"f_hz": 100.0, "zeta": 0.0}]
        with pytest.raises(InvalidParameterError, match="zeta must be > 0") as info:
            sweep(plant_numbers, bad, scheduler_address=address)
        assert any("in sweep case 'case 4'" in note for note in info.value.__notes__)
