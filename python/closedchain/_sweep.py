"""``closedchain.simulate_many``: many scenario runs in parallel on all cores.

The batch is Rust (``closedchain._native._simulate_many``): a local rayon pool of ``workers``
threads, each run with its own controller and simulator (the same runner and recording sink as
:func:`closedchain.simulate`), the GIL released for the whole batch. This module checks the
arguments and turns what it returns into :class:`SimulationResult` objects, in input order.

For a study larger than one machine, the same inputs and outputs pickle (a :class:`Scenario`
pickles as its TOML text; a :class:`SimulationResult` as its arrays), so the runs can be
submitted to Dask distributed or Ray instead: see ``examples/monte_carlo_dask.py``.
"""

from __future__ import annotations

import dataclasses
import operator
from typing import Any, Callable, Dict, Iterable, List, Optional, Union

from closedchain._native import Scenario, _simulate_many
from closedchain._simulation import SIGNALS, SimulationResult, _progress_callback

__all__ = ["simulate_many"]


def _result(scenario: Scenario, signals: Dict[str, Any], summary: Dict[str, Any], text: str) -> SimulationResult:
    """A :class:`SimulationResult` built as :func:`closedchain.simulate` builds its own."""
    names = [f"arm{i + 1}/{j}" for i, arm in enumerate(scenario.truth.arms) for j in arm.joint_names]
    extra: Dict[str, Any] = {}
    if "scenario" in {f.name for f in dataclasses.fields(SimulationResult)}:
        extra["scenario"] = scenario
    return SimulationResult(
        **{name: signals[name] for name in SIGNALS},
        summary=dict(summary),
        summary_text=text,
        joint_names=names,
        log=None,
        **extra,
    )


def simulate_many(
    scenarios: Iterable[Scenario],
    *,
    workers: Optional[int] = None,
    duration: Optional[float] = None,
    progress: Union[bool, Callable[[float], None]] = False,
) -> List[SimulationResult]:
    """Runs every scenario (each as :func:`closedchain.simulate` would, with its own controller
    and simulator) in parallel and returns their results **in input order**.

    Args:
        scenarios: an iterable of :class:`Scenario` (the same object may appear more than once).
        workers: number of threads, ≥ 1; None: one per core. The pool is local to this call.
        duration: simulated seconds of every run, finite and > 0; None: each scenario's own.
        progress: True: a progress bar of the whole batch on stderr; a callable: called with
            the completed fraction of the batch (0–1) as it moves, on the calling thread;
            False: nothing.

    Returns:
        One :class:`SimulationResult` per scenario, the same arrays bit for bit as
        ``[simulate(s, duration=duration, check=False) for s in scenarios]``.

    A run that stops early — it diverges, reaches a singular state (eq. 50) or hits a bug in
    the core — does **not** raise: its result holds the samples up to then and
    ``result.stopped`` says why; the other runs go on. Check ``[r for r in results if
    r.stopped]``.

    The GIL is released for the whole batch. Ctrl-C (or an exception from ``progress``) stops
    every run at its next step; the exception is then raised with the partial results (in
    order) as its ``results`` attribute. An exception from the last call of ``progress``
    (1.0, once every run has finished) is raised the same way, with the finished results.

    Raises:
        TypeError: an item is not a :class:`Scenario`, or ``workers`` is not an int.
        ValueError: ``workers`` < 1 or a bad ``duration``.
        KeyboardInterrupt: Ctrl-C.
    """
    items = list(scenarios)
    for i, s in enumerate(items):
        if not isinstance(s, Scenario):
            raise TypeError(f"scenarios[{i}]: expected a closedchain.Scenario, got {type(s).__name__!r}")
    n_workers: Optional[int] = None
    if workers is not None:
        if isinstance(workers, bool):
            raise TypeError("workers: expected an int ≥ 1 or None, got a bool")
        try:
            n_workers = operator.index(workers)
        except TypeError:
            raise TypeError(f"workers: expected an int ≥ 1 or None, got {type(workers).__name__!r}") from None
        if n_workers < 1:
            raise ValueError(f"workers: expected an int ≥ 1 or None (all cores), got {n_workers}")
    if duration is not None:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)):
            raise TypeError(f"duration: expected a float (s) or None, got {type(duration).__name__!r}")
        duration = float(duration)
    callback = _progress_callback(progress)
    runs, error = _simulate_many(items, n_workers, duration, callback)
    results = [_result(s, *run) for s, run in zip(items, runs)]
    if error is not None:
        try:
            setattr(error, "results", results)  # noqa: B010 (any exception type)
        except AttributeError:  # pragma: no cover - an exception type without a __dict__
            pass
        raise error
    return results
