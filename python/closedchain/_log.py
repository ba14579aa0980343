"""``closedchain.read_log``: an MCAP log written by ``closedchain simulate`` or by
:func:`closedchain.simulate` (``log=``), read back into a :class:`SimulationResult`.

Signals come from the topics ``/joint_states``, ``/object``, ``/wrenches`` and ``/diagnostics``
(one message per sample, in log-time order; ``t`` is the log time in seconds). The scenario is
rebuilt from the metadata record ``scenario`` (key ``toml``) with the URDFs attached to the log,
so the result carries it (``result.scenario``) for plots and for what the log does not hold:

- ``desired_acceleration`` is not logged: it is sampled from the rebuilt scenario's trajectory
  at each ``t`` (NaN when the scenario cannot be rebuilt);
- the log holds no run summary: ``summary`` is recomputed from the logged samples (RMS and max
  over the samples at the log rate, not over every control step as ``simulate`` does; torque
  peaks from ``tau_applied`` at those samples; ``steps_over_limit`` counts samples;
  ``wall_time``/``real_time_factor`` are NaN and ``steps`` is None). ``summary["source"]`` is
  ``"recomputed from the logged samples"``.

**Unfinished logs.** A log whose writer was killed (SIGKILL, power loss, a full disk) has no
summary section or footer, and the indexed reader refuses it. It is then read by streaming its
records from the start: every complete chunk (its CRC checked) is recovered, the cut one is
dropped, and only the samples every topic holds are kept. Such a result says so: a
:class:`LogIncompleteWarning` and ``result.incomplete`` read ``"log is incomplete: N samples
recovered up to t = … s"`` (also the summary's ``stopped``). An unfinished log of a run in
progress is the ``.<name>.<pid>-<n>.partial`` file beside the target (the target itself is
written only when the log is finished).

Reading needs the ``mcap`` package (``pip install closedchain[log]``).
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from closedchain._native import LOG_FIELDS, SIGNALS, SUMMARY_FIELDS, Scenario, load_scenario_string
from closedchain._simulation import SimulationResult, summary_table

__all__ = ["LogIncompleteWarning", "read_log", "scenario_from_log"]


class LogIncompleteWarning(UserWarning):
    """An MCAP log was not finished (no summary or footer): only its complete chunks were read."""


#: The topics read back, in the core's order (``/joint_states`` first: it holds the joint names).
_TOPICS = tuple(dict.fromkeys(topic for topic, *_ in LOG_FIELDS))


def _reader_module() -> Any:
    try:
        from mcap.reader import make_reader
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "closedchain.read_log needs the 'mcap' package: pip install mcap "
            "(or pip install 'closedchain[log]')"
        ) from e
    return make_reader


_Messages = Dict[str, List[Tuple[int, Dict[str, Any]]]]


def _read(path: Path) -> Tuple[_Messages, Dict[str, Dict[str, str]], Dict[str, bytes], bool]:
    """The log's messages per topic, metadata and attachments, and whether it was finished
    (read through its index); an unfinished one is streamed (:func:`_stream`)."""
    make_reader = _reader_module()
    messages: _Messages = {t: [] for t in _TOPICS}
    metadata: Dict[str, Dict[str, str]] = {}
    attachments: Dict[str, bytes] = {}
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            for _, channel, message in reader.iter_messages(topics=list(_TOPICS), log_time_order=True):
                messages[channel.topic].append((message.log_time, json.loads(message.data)))
        with open(path, "rb") as f:
            reader = make_reader(f)
            for m in reader.iter_metadata():
                metadata[m.name] = dict(m.metadata)
            for a in reader.iter_attachments():
                attachments[a.name] = bytes(a.data)
        return messages, metadata, attachments, True
    except (OSError, ImportError, MemoryError):
        raise
    except Exception:
        # No footer or summary (an unfinished log), or a damaged index: stream it.
        return (*_stream(path), False)


def _stream(path: Path) -> Tuple[_Messages, Dict[str, Dict[str, str]], Dict[str, bytes]]:
    """Every record of `path` from its start until the first one that is cut or damaged: the
    messages of complete chunks (CRCs checked), metadata and attachments."""
    from mcap.records import Attachment, Channel, Message, Metadata
    from mcap.stream_reader import StreamReader

    messages: _Messages = {t: [] for t in _TOPICS}
    metadata: Dict[str, Dict[str, str]] = {}
    attachments: Dict[str, bytes] = {}
    topics: Dict[int, str] = {}
    with open(path, "rb") as f:
        # A record longer than the file is damage, not a reason to allocate it.
        size = os.fstat(f.fileno()).st_size
        reader = StreamReader(f, validate_crcs=True, record_size_limit=max(size, 1))
        try:
            for record in reader.records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    topic = topics.get(record.channel_id)
                    if topic in messages:
                        messages[topic].append((record.log_time, json.loads(record.data)))
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment):
                    attachments[record.name] = bytes(record.data)
        except (OSError, MemoryError):
            raise
        except Exception:
            # The end of what was written: a cut record or chunk (EndOfFile, a short read, a bad
            # CRC, a zstd frame cut short, JSON cut short). Everything before it is kept.
            pass
    for rows in messages.values():
        rows.sort(key=lambda row: row[0])
    return messages, metadata, attachments


_URDF_KEY = re.compile(r'^(\s*urdf\s*=\s*)"([^"]*)"', re.MULTILINE)


def _scenario(text: str, attachments: Dict[str, bytes]) -> Scenario:
    """Rebuilds the scenario: with the models embedded in the package (``base_dir=None``:
    ``ur5.urdf``, ``panda.urdf`` by file name) when the log's attachments are those models (or
    it has none); otherwise with the log's own URDFs (each ``urdf = "…"`` of the text pointed at
    the attachment of the same file name)."""
    try:
        embedded = load_scenario_string(text, base_dir=None)
        if not attachments or {Path(n).name: t.encode() for n, t in embedded.urdfs.items()} == {
            Path(n).name: b for n, b in attachments.items()
        }:
            return embedded
    except Exception:
        embedded = None
    if attachments:
        # URDFs that are not the embedded ones: load them from a temporary folder (the
        # scenario keeps their text; it pickles only where the same files exist).
        with tempfile.TemporaryDirectory(prefix="closedchain-log-") as d:
            for name, data in attachments.items():
                (Path(d) / Path(name).name).write_bytes(data)

            def local(m: "re.Match[str]") -> str:
                name = Path(m.group(2)).name
                return m.group(1) + json.dumps(name) if name in {Path(a).name for a in attachments} else m.group(0)

            try:
                return load_scenario_string(_URDF_KEY.sub(local, text), base_dir=d)
            except Exception:
                if embedded is None:
                    raise
    if embedded is None:
        return load_scenario_string(text, base_dir=None)
    return embedded


def scenario_from_log(path: Union[str, "os.PathLike[str]"]) -> Scenario:
    """The scenario a log was written from (its metadata ``scenario.toml`` and attached URDFs).

    Raises:
        ValueError: the log has no scenario metadata.
        ModelError: the scenario cannot be rebuilt.
    """
    _, metadata, attachments, _ = _read(Path(path))
    text = metadata.get("scenario", {}).get("toml")
    if text is None:
        raise ValueError(f"{path}: no 'scenario' metadata record with a 'toml' key")
    return _scenario(text, attachments)


def _column(messages: List[Dict[str, Any]], key: str, kind: str, optional: bool) -> np.ndarray:
    """One signal from field ``key`` of a topic's messages (``LOG_FIELDS``' ``kind``); a log
    written before an ``optional`` field existed lacks it: NaN, 0 or empty rows."""
    absent: Any = {"number": math.nan, "count": 0, "row": [], "per_arm": []}.get(kind)
    if optional:
        values = [m.get(key, absent) for m in messages]
    else:
        values = [m[key] for m in messages]
    if kind == "count":
        return np.array(values, dtype=np.int64)
    if kind == "number":
        return np.array(values, dtype=np.float64)
    if kind == "quaternion":
        values = [[q["x"], q["y"], q["z"], q["w"]] for q in values]
    a = np.array(values, dtype=np.float64).reshape(len(values), len(values[0]) if values else 0)
    return a.reshape(len(values), -1, 6) if kind == "per_arm" else a


def _summary(r: Dict[str, np.ndarray], name: str, scenario: Optional[Scenario], stopped: Optional[str]) -> Dict[str, Any]:
    t = r["t"]
    pe = r["pose_error"]
    ep = np.linalg.norm(pe[:, :3], axis=1)
    er = np.linalg.norm(pe[:, 3:], axis=1)
    ee = np.linalg.norm(r["eps"] - r["eps_desired"], axis=1)

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x * x))) if x.size else 0.0

    def mx(x: np.ndarray) -> float:
        return float(np.max(x)) if x.size else 0.0

    peaks: List[Tuple[float, float]] = []
    if scenario is not None:
        tau = np.abs(r["tau_applied"])
        chain = scenario.truth
        for arm, off in zip(chain.arms, chain.offsets):
            ta = tau[:, off : off + arm.dof]
            effort = arm.limits["effort"]
            ok = np.isfinite(effort) & (effort > 0)
            ratio = ta[:, ok] / effort[ok] if ok.any() and ta.size else np.zeros((0,))
            peaks.append((mx(ta.ravel()), mx(ratio.ravel())))
    balance = r["energy_balance"]
    energy = r["energy"]
    work = float(energy[-1] - energy[0] - balance[-1]) if t.size else 0.0
    recomputed = {
        "name": name,
        "steps": None,
        "sim_time": float(t[-1]) if t.size else 0.0,
        "wall_time": math.nan,
        "real_time_factor": math.nan,
        "position_error_rms": rms(ep),
        "position_error_max": mx(ep),
        "rotation_error_rms": rms(er),
        "rotation_error_max": mx(er),
        "eps_error_rms": rms(ee),
        "eps_error_max": mx(ee),
        "grasp_drift_m": mx(r["grasp_error_m"]),
        "grasp_drift_rad": mx(r["grasp_error_rad"]),
        "energy_balance_final": float(balance[-1]) if t.size else 0.0,
        "energy_balance_max": mx(np.abs(balance)),
        "work": work,
        "torque_peaks": peaks,
        "steps_over_limit": int(np.count_nonzero(r["torque_limit_violations"])),
        "torque_ratio_max": mx(r["torque_ratio"]),
        "friction_margin_min": float(np.min(r["friction_margins"])) if r["friction_margins"].size else None,
        "optimal_infeasible_steps": int(r["optimal_infeasible_steps"][-1]) if t.size else 0,
        "control_step_ns_mean": float(np.mean(r["control_step_ns"])) if t.size else 0.0,
        "control_step_ns_max": mx(r["control_step_ns"]),
        "stopped": stopped,
    }
    # The same fields as a run's summary, in its order (SUMMARY_FIELDS: the core's one list); a
    # field the core adds and this recomputation lacks is a KeyError here, not a silent gap.
    summary: Dict[str, Any] = {key: recomputed[key] for key in SUMMARY_FIELDS}
    summary["source"] = "recomputed from the logged samples"
    return summary


def read_log(path: Union[str, "os.PathLike[str]"], *, scenario: Optional[Scenario] = None) -> SimulationResult:
    """Loads an MCAP log of a run (from ``closedchain simulate`` or ``simulate(..., log=)``)
    into a :class:`SimulationResult` with the same arrays ``simulate`` returned.

    Args:
        path: the ``.mcap`` file.
        scenario: the scenario to attach to the result; None: rebuilt from the log's metadata
            and attachments (``result.scenario`` is None if that fails).

    The summary is recomputed from the logged samples (see the module docstring). An
    unfinished log (no summary section or footer: its writer was killed) is read by streaming
    its complete chunks; the result's ``incomplete`` (and its summary's ``stopped``) then reads
    ``"log is incomplete: N samples recovered up to t = … s"``, and a
    :class:`LogIncompleteWarning` says the same.

    Raises:
        ImportError: the ``mcap`` package is not installed.
        FileNotFoundError: no such file.
        ValueError: the file holds no ``/joint_states`` messages or no sample on every topic
            (also when an unfinished log holds not one complete chunk of messages).
    """
    path = Path(path)
    messages, metadata, attachments, finished = _read(path)
    counts = {topic: len(messages[topic]) for topic in _TOPICS}
    n = min(counts.values())
    if n == 0:
        why = "" if finished else " (the log is incomplete: not one whole sample could be recovered)"
        what = "no /joint_states messages"
        if counts["/joint_states"] > 0:
            what = f"no complete sample on {', '.join(_TOPICS)}"
        raise ValueError(f"{path}: {what}{why}; is it a closedchain log?")
    stopped = None
    incomplete = None
    if not finished:
        t_end = messages["/joint_states"][n - 1][0] * 1e-9
        incomplete = f"log is incomplete: {n} samples recovered up to t = {t_end:g} s"
        stopped = incomplete
        warnings.warn(f"{path}: {incomplete}", LogIncompleteWarning, stacklevel=2)
    elif len(set(counts.values())) != 1:
        # A run cut short mid-sample: keep the samples every topic holds.
        stopped = f"incomplete log: messages per topic {counts}"

    text = metadata.get("scenario", {}).get("toml")
    if scenario is None and text is not None:
        try:
            scenario = _scenario(text, attachments)
        except Exception:
            scenario = None

    rows = {topic: [m for _, m in messages[topic][:n]] for topic in _TOPICS}
    r: Dict[str, np.ndarray] = {}
    r["t"] = np.array([lt for lt, _ in messages["/joint_states"][:n]], dtype=np.float64) * 1e-9
    for topic, key, signal, kind, optional in LOG_FIELDS:
        r[signal] = _column(rows[topic], key, kind, optional)
    # Not logged: the reference's acceleration, from the rebuilt scenario's trajectory.
    acc = np.full((n, 6), np.nan)
    if scenario is not None:
        path_ = scenario.trajectory
        for i, t in enumerate(r["t"]):
            acc[i] = np.asarray(path_.sample(float(t))[2])
    r["desired_acceleration"] = acc
    missing = [name for name in SIGNALS if name not in r]
    if missing:  # pragma: no cover - the core's tables and SIGNALS disagree (a bug)
        raise RuntimeError(f"read_log: signals without a log field: {missing}")
    for a in r.values():
        a.setflags(write=False)

    name = scenario.name if scenario is not None else _toml_name(text)
    summary = _summary(r, name, scenario, stopped)
    return SimulationResult(
        **r,
        summary=summary,
        summary_text=summary_table(summary),
        joint_names=list(rows["/joint_states"][0]["name"]),
        log=path,
        scenario=scenario,
        incomplete=incomplete,
    )


def _toml_name(text: Optional[str]) -> str:
    if text is None:
        return ""
    m = re.search(r'^\s*name\s*=\s*"([^"]*)"', text, re.MULTILINE)
    return m.group(1) if m else ""
