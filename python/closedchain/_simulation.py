"""``closedchain.simulate``: run a scenario and get every logged signal as numpy arrays.

The run itself is Rust (``closedchain._native._simulate``: the core's scenario runner with the
GIL released, recording each sample at the log rate and, when asked, writing the same MCAP log
as ``closedchain simulate``); this module turns what it returns into a :class:`SimulationResult`.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from closedchain._native import SIGNALS as _NATIVE_SIGNALS
from closedchain._native import Scenario, SimulationError, _simulate, _summary_table

__all__ = ["SimulationResult", "simulate", "summary_table"]

_Array = npt.NDArray[Any]

#: The names of the signal arrays of a :class:`SimulationResult`, in order: the core's one list
#: (``cc_core::io::signals::SIGNALS``); the vectors, then the scalar diagnostics from
#: ``grasp_error_m`` on.
SIGNALS: Tuple[str, ...] = _NATIVE_SIGNALS


def _array() -> Any:
    return field(repr=False)


@dataclass(frozen=True)
class SimulationResult:
    """Every signal of one run, sampled at the scenario's log rate (the instants the MCAP log
    holds: sample i is message i of every topic). T = number of samples, N = joints, k = arms;
    world axes; 6-vectors linear first (twist ``[v; ω]``, wrench ``[f; n]``). Arrays are
    read-only float64 (``torque_limit_violations`` and ``optimal_infeasible_steps`` int64).

    Attributes:
        t: (T,) simulated time of each sample, s.
        q, qd: (T, N) joint positions (rad or m) and rates.
        tau_commanded: (T, N) torques the controller returned (after saturation when the
            scenario saturates), N·m or N.
        tau_applied: (T, N) torques applied to the truth.
        object_position: (T, 3) object CoM position, m.
        object_orientation: (T, 4) object orientation quaternion ``(x, y, z, w)``, ``w ≥ 0``.
        object_twist: (T, 6) ``[v_c; ω]`` of the CoM, eq. (36).
        desired_position, desired_orientation, desired_twist, desired_acceleration: the
            reference (minimum-jerk path) at each sample: (T, 3), (T, 4), (T, 6), (T, 6).
        pose_error: (T, 6) ``[p_d − p; log(R_d Rᵀ)]``, m and rad.
        wrenches: (T, k, 6) true contact wrenches f_ci the arms apply ON the object at their
            tool points (eq. 14: f = ΦY + Ψε).
        motion_wrenches, internal_wrenches: (T, k, 6) their motion-inducing (ΦY) and internal
            (Ψε, for any Ψ: f − ΦY) parts, by the scenario's load distribution Φ.
        eps: (T, 6(k−1)) ε = M f of the true wrenches in the controller's coordinates (eq. 9).
        eps_desired: (T, 6(k−1)) ε_d.
        friction_margins: (T, m) for the m point contacts the scenario's grasps declare (grasp
            then contact order; m = 0 without), at the log rate: ``μ f_n − ‖f_t‖`` (N) of each
            contact force of the most favourable split of the true grasp wrench (the smallest
            margin is as large as any split allows); negative: the pad would slip.
        grasp_error_m, grasp_error_rad: (T,) largest grasp drift, m and rad.
        a_qdot_norm: (T,) ‖A q̇‖, eq. (38).
        energy_balance: (T,) E(t) − E(0) − ∫τᵀq̇ dt, J.
        energy: (T,) E(t) = T + V of the arms and the object, J.
        schur_condition: (T,) a lower bound of cond(A D⁻¹ Aᵀ), eq. (50).
        control_step_ns: (T,) wall time of that control step, ns.
        torque_limit_violations: (T,) joints over their effort limit at that step.
        torque_ratio: (T,) largest ``|τ_j| / limit_j`` of the applied torques (1 = at a limit).
        optimal_infeasible_steps: (T,) control steps so far whose ``optimal`` internal-force
            program was infeasible (they kept the previous ε_d); 0 for the other kinds.
        summary: every field of the run summary (``name``, ``steps``, ``sim_time``,
            ``wall_time``, ``real_time_factor``, ``position_error_rms`` / ``_max`` (m),
            ``rotation_error_rms`` / ``_max`` (rad), ``eps_error_rms`` / ``_max``,
            ``grasp_drift_m``, ``grasp_drift_rad``, ``energy_balance_final``,
            ``energy_balance_max``, ``work`` (J), ``torque_peaks`` (per arm: (N·m, fraction of
            the limit)), ``steps_over_limit``, ``torque_ratio_max`` (largest ``|τ_j| / limit_j``),
            ``friction_margin_min`` (N, smallest over the contacts and the instants; None
            without contacts), ``optimal_infeasible_steps``, ``control_step_ns_mean`` /
            ``_max``, ``stopped``).
        summary_text: the summary table the command-line program prints.
        joint_names: ``arm{i}/<joint>`` for the N joints (as in ``/joint_states``).
        log: the MCAP file written (or read, for :func:`read_log`), or None.
        scenario: the :class:`Scenario` that was run (rebuilt from the log's metadata by
            :func:`read_log`), or None; plots take the arms, limits and object from it.
        incomplete: for :func:`read_log` of an unfinished log (its writer was killed, the
            machine lost power, the disk filled up): ``"log is incomplete: N samples recovered
            up to t = … s"``; None for a finished log and for :func:`simulate`.
    """

    t: _Array = _array()
    q: _Array = _array()
    qd: _Array = _array()
    tau_commanded: _Array = _array()
    tau_applied: _Array = _array()
    object_position: _Array = _array()
    object_orientation: _Array = _array()
    object_twist: _Array = _array()
    desired_position: _Array = _array()
    desired_orientation: _Array = _array()
    desired_twist: _Array = _array()
    desired_acceleration: _Array = _array()
    pose_error: _Array = _array()
    wrenches: _Array = _array()
    motion_wrenches: _Array = _array()
    internal_wrenches: _Array = _array()
    eps: _Array = _array()
    eps_desired: _Array = _array()
    friction_margins: _Array = _array()
    grasp_error_m: _Array = _array()
    grasp_error_rad: _Array = _array()
    a_qdot_norm: _Array = _array()
    energy_balance: _Array = _array()
    energy: _Array = _array()
    schur_condition: _Array = _array()
    control_step_ns: _Array = _array()
    torque_limit_violations: _Array = _array()
    torque_ratio: _Array = _array()
    optimal_infeasible_steps: _Array = _array()
    summary: Dict[str, Any] = field(default_factory=dict, repr=False)
    summary_text: str = field(default="", repr=False)
    joint_names: List[str] = field(default_factory=list, repr=False)
    log: Optional[Path] = None
    scenario: Optional[Scenario] = field(default=None, repr=False, compare=False)
    incomplete: Optional[str] = field(default=None, repr=False)

    @property
    def samples(self) -> int:
        """T, the number of samples."""
        return int(self.t.shape[0])

    @property
    def stopped(self) -> Optional[str]:
        """Why the run ended early (divergence, interrupt, a log failure), or None."""
        s = self.summary.get("stopped")
        return None if s is None else str(s)

    def signals(self) -> Dict[str, _Array]:
        """Every signal array by name (the attributes above, ``t`` first)."""
        return {name: getattr(self, name) for name in SIGNALS}

    def to_dataframe(self) -> Any:
        """Every signal as one ``pandas.DataFrame``: index ``t`` (s), one column per scalar.

        Columns (N joints named ``arm{i}/<joint>``, k grasps, ``c = 6(k−1)``)::

            q[arm1/shoulder_pan_joint] … qd[…] tau_commanded[…] tau_applied[…]
            object.position.{x,y,z}  object.orientation.{x,y,z,w}
            object.twist.v.{x,y,z}  object.twist.omega.{x,y,z}
            desired.position.{x,y,z}  desired.orientation.{x,y,z,w}
            desired.twist.{v,omega}.{x,y,z}  desired.acceleration.{v,omega}.{x,y,z}
            pose_error.p.{x,y,z}  pose_error.r.{x,y,z}
            wrench.grasp{i}.{f,n}.{x,y,z}  motion_wrench.grasp{i}…  internal_wrench.grasp{i}…
            eps[0] … eps[c−1]  eps_desired[0] …  friction_margin[0] … friction_margin[m−1]
            diagnostics.grasp_error_m  diagnostics.grasp_error_rad  diagnostics.a_qdot_norm
            diagnostics.energy_balance  diagnostics.energy  diagnostics.schur_condition
            diagnostics.control_step_ns  diagnostics.torque_limit_violations
            diagnostics.torque_ratio  diagnostics.optimal_infeasible_steps

        Raises:
            ImportError: pandas is not installed (``pip install 'closedchain[pandas]'``).
        """
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "SimulationResult.to_dataframe needs pandas: pip install pandas "
                "(or pip install 'closedchain[pandas]'); the signals are also numpy arrays "
                "(result.signals())"
            ) from e
        cols: Dict[str, _Array] = {}
        names = self.joint_names or [f"{j}" for j in range(self.q.shape[1])]
        for sig in ("q", "qd", "tau_commanded", "tau_applied"):
            a = getattr(self, sig)
            for j, name in enumerate(names):
                cols[f"{sig}[{name}]"] = a[:, j]
        xyz, xyzw = "xyz", "xyzw"

        def twist(prefix: str, a: _Array, lin: str = "v", ang: str = "omega") -> None:
            for j in range(3):
                cols[f"{prefix}.{lin}.{xyz[j]}"] = a[:, j]
            for j in range(3):
                cols[f"{prefix}.{ang}.{xyz[j]}"] = a[:, 3 + j]

        for prefix, pos, ori, tw in (
            ("object", self.object_position, self.object_orientation, self.object_twist),
            ("desired", self.desired_position, self.desired_orientation, self.desired_twist),
        ):
            for j in range(3):
                cols[f"{prefix}.position.{xyz[j]}"] = pos[:, j]
            for j in range(4):
                cols[f"{prefix}.orientation.{xyzw[j]}"] = ori[:, j]
            twist(f"{prefix}.twist", tw)
        twist("desired.acceleration", self.desired_acceleration)
        twist("pose_error", self.pose_error, "p", "r")
        for prefix, w in (
            ("wrench", self.wrenches),
            ("motion_wrench", self.motion_wrenches),
            ("internal_wrench", self.internal_wrenches),
        ):
            for i in range(w.shape[1]):
                twist(f"{prefix}.grasp{i + 1}", w[:, i, :], "f", "n")
        for sig, col in (("eps", "eps"), ("eps_desired", "eps_desired"), ("friction_margins", "friction_margin")):
            a = getattr(self, sig)
            for j in range(a.shape[1]):
                cols[f"{col}[{j}]"] = a[:, j]
        for sig in SIGNALS[SIGNALS.index("grasp_error_m") :]:
            cols[f"diagnostics.{sig}"] = getattr(self, sig)
        index = pd.Index(np.asarray(self.t), name="t")
        return pd.DataFrame({k: np.asarray(v) for k, v in cols.items()}, index=index)

    def __str__(self) -> str:
        return self.summary_text

    def __repr__(self) -> str:
        n = self.q.shape[1] if self.q.ndim == 2 else 0
        k = self.wrenches.shape[1] if self.wrenches.ndim == 3 else 0
        name = self.summary.get("name", "")
        end = float(self.t[-1]) if self.samples else 0.0
        stopped = f", stopped={self.stopped!r}" if self.stopped else ""
        return f"SimulationResult(name={name!r}, samples={self.samples}, N={n}, k={k}, t_end={end:g}{stopped})"


def summary_table(summary: Dict[str, Any]) -> str:
    """A plain-text table of a run summary (the fields of :attr:`SimulationResult.summary`):
    the core's one table, the one ``closedchain simulate`` prints and ``summary_text`` holds.
    A field that is missing (or None) reads ``n/a``; a ``source`` (a summary recomputed from a
    log) gets a row of its own."""
    return _summary_table(summary)


def _progress_callback(progress: Union[bool, Callable[[float], None]]) -> Optional[Callable[[float], None]]:
    """The callback for a ``progress`` argument: a bar on stderr (True), none (False), or it."""
    if progress is True:
        return _progress_bar()
    if progress is False:
        return None
    if callable(progress):
        return progress
    raise TypeError(f"progress: expected a bool or a callable, got {type(progress).__name__!r}")


def _progress_bar(stream: Any = None) -> Callable[[float], None]:
    out = stream if stream is not None else sys.stderr

    def show(fraction: float) -> None:
        width = 40
        filled = int(round(width * fraction))
        out.write(f"\r[{'#' * filled}{' ' * (width - filled)}] {100.0 * fraction:5.1f} %")
        if fraction >= 1.0:
            out.write("\n")
        out.flush()

    return show


def simulate(
    scenario: Scenario,
    *,
    duration: Optional[float] = None,
    log: Optional[Union[str, "os.PathLike[str]"]] = None,
    progress: Union[bool, Callable[[float], None]] = False,
    check: bool = True,
) -> SimulationResult:
    """Runs ``scenario`` (controller and simulator in a loop, report §7 and DESIGN §5) for
    ``duration`` s (default: the scenario's) and returns every signal at its log rate.

    Args:
        scenario: from :func:`load_scenario` or :func:`load_scenario_string`.
        duration: simulated seconds, finite and > 0; None: ``scenario.duration``.
        log: a path: also write the MCAP log the command-line program writes (topics
            ``/tf``, ``/scene``, ``/joint_states``, ``/object``, ``/wrenches``, ``/diagnostics``;
            the scenario text as metadata; the URDFs attached). The file is complete and
            readable after a normal end, a divergence or Ctrl-C. It is written beside the
            path and renamed over it when finished (a file already there stays whole until
            then); a path that is the scenario's own file or one of its URDFs is refused.
        progress: True: a progress bar on stderr; a callable: called with the completed
            fraction (0–1) about 100 times; False: nothing.
        check: when the run stops early (divergence, a singular state, a log failure), raise
            :class:`SimulationError` (its ``result`` is the run up to then); False: return the
            result, with ``result.stopped`` saying why.

    The run releases the GIL. Ctrl-C (or an exception from ``progress``) stops it at the next
    progress call; the log is finished, then the exception is raised with the partial result as
    its ``result`` attribute.

    A run longer than ``simulation.max_steps`` integration steps (duration / dt × substeps,
    default 10⁷), or with ``dt`` longer than the duration, is refused before it starts; one of
    more than 10⁶ steps gives a ``RuntimeWarning`` with the step count. Ctrl-C is honoured
    within about 0.1 s plus one control period, however long the run. The last sample is the
    final instant, ``t = duration``.

    Raises:
        ValueError: a bad ``duration``.
        ModelError: the run is too long or shorter than one step (names the key).
        OSError: the log file cannot be created (the OS error is given), or is an input file.
        SimulationError: the run stopped early and ``check`` is true.
        KeyboardInterrupt: Ctrl-C.
    """
    callback = _progress_callback(progress)
    log_path = None if log is None else Path(log)
    signals, summary, text, error, stop = _simulate(
        scenario, duration, None if log_path is None else str(log_path), callback
    )
    names = [f"arm{i + 1}/{j}" for i, arm in enumerate(scenario.truth.arms) for j in arm.joint_names]
    result = SimulationResult(
        **{name: signals[name] for name in SIGNALS},
        summary=dict(summary),
        summary_text=text,
        joint_names=names,
        log=log_path,
        scenario=scenario,
    )
    if error is not None:
        try:
            setattr(error, "result", result)  # noqa: B010 (any exception type)
        except AttributeError:  # pragma: no cover - an exception type without a __dict__
            pass
        raise error
    stopped = result.stopped
    if stopped is not None and stop is not None and check:
        # The core's fields, not a parse of its message.
        err = SimulationError(stopped)
        err.step, err.time, err.reason = stop
        err.result = result
        raise err
    return result

