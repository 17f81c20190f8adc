"""One sweep helper: a function evaluated over many cases on a standard executor.

The study's sweeps (the 54-case evaluations, the weight sweeps, the interpretation sweep) are
each "call one function with many keyword sets and collect the results in case order".
:func:`sweep` does that on one of three executors, none of them home-made:

* ``"process"`` (the default): :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``spawn`` start method (a fresh interpreter per worker, as on macOS and Windows; no fork of a
  process that already holds BLAS threads);
* ``"serial"``: in this process, in case order (debugging, profiling, tiny sweeps);
* ``"dask"``: a ``dask.distributed`` cluster, the one at ``scheduler_address`` when given, else a
  :class:`~dask.distributed.LocalCluster` of worker processes started for the sweep and closed
  after it.  Optional: ``pip install dostudy[dask]``.

The result does not depend on the executor: every case runs the same function on the same
arguments in a single thread of a Python process, and the results come back in case order
(tested for exact equality of floats).  Bit-identical floats across processes need the same
BLAS threading in each; the process pool inherits this process's environment (the project runs
with ``OPENBLAS_NUM_THREADS=1``) and dask's nanny starts its workers with one BLAS thread.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import pickle
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import pandas as pd

from ..errors import InvalidParameterError, OptionalDependencyError
from ..validation import check_int

__all__ = ["EXECUTORS", "sweep"]

#: The executors :func:`sweep` knows.
EXECUTORS = ("process", "serial", "dask")

#: ``progress(done, total, case)`` after each finished case (``case`` its name).
ProgressCallback = Callable[[int, int, str], None]


def _call_case(function: Callable[..., Any], kwargs: dict) -> Any:
    """Run one case (top level, so that worker processes can unpickle it by name)."""
    return function(**kwargs)


def _named_cases(cases) -> tuple[list[str], list[dict], bool]:
    """``(names, kwargs, named)`` from a mapping ``name -> kwargs`` or a sequence of kwargs."""
    if isinstance(cases, Mapping):
        names, kwargs, named = [str(k) for k in cases], list(cases.values()), True
    elif isinstance(cases, Sequence) and not isinstance(cases, (str, bytes)):
        names, kwargs, named = [f"case {i}" for i in range(len(cases))], list(cases), False
    else:
        raise InvalidParameterError(
            f"cases must be a sequence of keyword dicts or a mapping name -> keyword dict, got "
            f"{type(cases).__name__}"
        )
    for name, kw in zip(names, kwargs, strict=True):
        if not isinstance(kw, Mapping) or not all(isinstance(k, str) for k in kw):
            raise InvalidParameterError(
                f"cases[{name!r}] must be a dict of keyword arguments (str keys), got {type(kw).__name__}"
            )
    if named and len(set(names)) != len(names):
        raise InvalidParameterError("cases has two names that are equal as strings; give distinct names")
    return names, [dict(kw) for kw in kwargs], named


def _resolve_executor(executor: str | None, scheduler_address: str | None) -> str:
    if executor is None:
        return "dask" if scheduler_address is not None else "process"
    if executor not in EXECUTORS:
        raise InvalidParameterError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if scheduler_address is not None and executor != "dask":
        raise InvalidParameterError(
            f"scheduler_address={scheduler_address!r} is for executor='dask', got executor={executor!r}; "
            "drop one of them"
        )
    return executor


def _check_picklable(function: Callable[..., Any], kwargs: list[dict]) -> None:
    """Raise early, with the reason, if spawned worker processes could not receive the function or a case.

    (Dask pickles with cloudpickle, which also takes lambdas and closures: no check there.)
    """
    main = sys.modules.get("__main__")
    if getattr(function, "__module__", None) == "__main__" and not hasattr(main, "__file__"):
        raise InvalidParameterError(
            f"function {getattr(function, '__qualname__', function)!r} is defined in an interactive "
            "session (a notebook or the REPL), which a spawned worker process cannot import; move it "
            "into a module, or use executor='serial' or 'dask'"
        )
    try:
        pickle.dumps(function)
    except Exception as exc:
        raise InvalidParameterError(
            f"function cannot be pickled for a worker process ({exc}); give a top-level function of a "
            "module (not a lambda or a closure), or use executor='serial' or 'dask'"
        ) from exc
    for i, kw in enumerate(kwargs):
        try:
            pickle.dumps(kw)
        except Exception as exc:
            raise InvalidParameterError(f"case {i} cannot be pickled for a worker process: {exc}") from exc


def _name_the_case(exc: BaseException, name: str, kwargs: dict) -> None:
    """Add a note naming the failing case to the exception (its type is kept, so callers still catch it)."""
    shown = ", ".join(f"{k}={v!r}" for k, v in kwargs.items())
    if len(shown) > 300:
        shown = shown[:300] + " ..."
    exc.add_note(f"in sweep case {name!r}: function({shown})")


def _run_serial(function, names, kwargs, progress) -> list:
    results = []
    for i, (name, kw) in enumerate(zip(names, kwargs, strict=True)):
        try:
            results.append(function(**kw))
        except Exception as exc:
            _name_the_case(exc, name, kw)
            raise
        if progress is not None:
            progress(i + 1, len(names), name)
    return results


def _collect(futures: dict, names, kwargs, progress, wait_next, cancel) -> list:
    """Results in case order from ``futures`` (future -> case index), as they finish."""
    results: list = [None] * len(names)
    done = 0
    for fut in wait_next(list(futures)):
        i = futures[fut]
        try:
            results[i] = fut.result()
        except Exception as exc:
            cancel()
            _name_the_case(exc, names[i], kwargs[i])
            raise
        done += 1
        if progress is not None:
            progress(done, len(names), names[i])
    return results


def _run_processes(function, names, kwargs, max_workers, progress) -> list:
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=max_workers, mp_context=context) as pool:
        futures = {pool.submit(_call_case, function, kw): i for i, kw in enumerate(kwargs)}
        cancel = lambda: pool.shutdown(wait=False, cancel_futures=True)  # noqa: E731 (the running cases finish)
        return _collect(futures, names, kwargs, progress, cf.as_completed, cancel)


def _run_dask(function, names, kwargs, max_workers, scheduler_address, progress) -> list:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise OptionalDependencyError(
            f"executor='dask' needs dask.distributed ({exc}); install the optional extra: "
            "pip install dostudy[dask]"
        ) from exc
    cluster = None
    if scheduler_address is None:
        cluster = LocalCluster(
            n_workers=max_workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = Client(scheduler_address)
    try:
        futures = {client.submit(_call_case, function, kw, pure=False): i for i, kw in enumerate(kwargs)}
        return _collect(futures, names, kwargs, progress, as_completed, lambda: client.cancel(list(futures)))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def sweep(
    function: Callable[..., Any],
    cases: Sequence[Mapping[str, Any]] | Mapping[str, Mapping[str, Any]],
    *,
    executor: str | None = None,
    max_workers: int | None = None,
    scheduler_address: str | None = None,
    progress: ProgressCallback | None = None,
    as_frame: bool | None = None,
):
    """Evaluate ``function(**kwargs)`` for every case and return the results in case order.

    Parameters
    ----------
    function : callable
        The evaluation of one case.  For ``"process"`` it must be picklable by reference: a
        top-level function of an importable module (not a lambda, a closure, or a function
        defined in a notebook); ``functools.partial`` of such a function is fine.
    cases : sequence of dict or mapping of str to dict
        The keyword arguments of each case.  A sequence names its cases ``"case 0"``,
        ``"case 1"`` ...; a mapping ``name -> kwargs`` names them by its keys (and indexes a
        returned frame by them).
    executor : {"process", "serial", "dask"}, optional
        Where the cases run (module docstring).  Default ``"dask"`` when ``scheduler_address``
        is given, else ``"process"``.
    max_workers : int, optional
        Worker processes of ``"process"`` and of a local dask cluster, ``>= 1`` (default
        ``min(len(cases), os.cpu_count())``); ignored by ``"serial"`` and by a remote scheduler
        (its cluster has its own workers).
    scheduler_address : str, optional
        Address of a running dask scheduler, e.g. ``"tcp://10.0.0.5:8786"``.
    progress : callable, optional
        ``progress(done, total, case_name)`` in this process after each finished case (in the
        order the cases finish).
    as_frame : bool, optional
        Return a :class:`pandas.DataFrame` with one row per case (``True``) or the list
        (``False``).  Default: a frame when every result is a dict, else the list.

    Returns
    -------
    list or pandas.DataFrame
        ``results[i]`` is the result of case ``i`` whatever the executor and the order in which
        the cases finished.

    Raises
    ------
    InvalidParameterError
        An unknown ``executor``, ``scheduler_address`` with another executor, ``max_workers < 1``,
        malformed cases, or a function or case that worker processes cannot receive.
    OptionalDependencyError
        ``executor="dask"`` without dask installed.
    Exception
        The first case that fails (in the order the cases finish) re-raises its exception, of
        its own type, with a note naming the case and its arguments; the cases not yet started
        are cancelled.

    Examples
    --------
    A list of results, and a frame (indexed by the case names) when each result is a dict:

    >>> sweep(pow, [{"base": 2, "exp": 10}, {"base": 3, "exp": 2}], executor="serial")
    [1024, 9]
    >>> cases = {"low": {"f_hz": 100.0}, "high": {"f_hz": 3000.0}}
    >>> sweep(dict, cases, executor="serial")  # doctest: +NORMALIZE_WHITESPACE
            f_hz
    case
    low    100.0
    high  3000.0
    """
    names, kwargs, named = _named_cases(cases)
    executor = _resolve_executor(executor, scheduler_address)
    if max_workers is not None:
        max_workers = check_int("max_workers", max_workers)
        if max_workers < 1:
            raise InvalidParameterError(f"max_workers must be >= 1, got {max_workers}")
    if not kwargs:
        results: list = []
    elif executor == "serial":
        results = _run_serial(function, names, kwargs, progress)
    else:
        workers = max_workers or min(len(kwargs), os.cpu_count() or 1)
        if executor == "process":
            _check_picklable(function, kwargs)
            results = _run_processes(function, names, kwargs, workers, progress)
        else:
            results = _run_dask(function, names, kwargs, workers, scheduler_address, progress)
    if as_frame is None:
        as_frame = bool(results) and all(isinstance(r, dict) for r in results)
    if not as_frame:
        return results
    return pd.DataFrame(list(results), index=pd.Index(names, name="case") if named else None)
