"""``closedchain.view``: a run replayed in 3-D in the browser, as one self-contained HTML file.

The page draws each arm from its URDF visuals (boxes, cylinders, spheres, and STL/OBJ/DAE
meshes found next to the URDF), the object box, the desired pose as a translucent ghost with
its axes, the world frame, and per grasp the total force on the object (orange) and its
internal part (magenta), 0.01 m/N as on the log's ``/scene``; a timeline (play/pause, slider,
time, speed ×0.25–×4), an orbit/zoom camera, and an overlay of the scalars of the instant.

Everything is inside the file: the three.js bundle of the ``meshcat`` package (read from the
installed package, never from the network), the geometry, and the pose of every link at each
frame as base64 float32 arrays. The poses are the core's forward kinematics
(:meth:`Arm.link_poses`) of the logged joint positions, resampled to ``fps``.

``python -m closedchain view RUN.mcap -o RUN.html`` writes the page of a log.
"""

from __future__ import annotations

import base64
import html
import importlib.util
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from closedchain._simulation import SimulationResult
from closedchain._urdf_visuals import UrdfVisuals, Visual, urdf_visuals

__all__ = ["View", "view", "FORCE_SCALE_M_PER_N"]

#: Length of the force arrows, m per N (as in the log's ``/scene``).
FORCE_SCALE_M_PER_N = 0.01
_TEMPLATE = Path(__file__).with_name("_view.html")
_SCALARS = (
    ("error_position_mm", "tracking error, position", "mm"),
    ("error_rotation_mrad", "tracking error, rotation", "mrad"),
    ("eps_error", "‖ε − ε_d‖", "N, N·m"),
    ("grasp_drift_mm", "grasp drift", "mm"),
    ("grasp_drift_mrad", "grasp drift, rotation", "mrad"),
    ("torque_ratio", "largest |τ| / limit", ""),
)


def _three_js() -> str:
    """The three.js bundle (r132, MIT) of the installed ``meshcat`` package: a UMD script that
    defines ``MeshCat.THREE``."""
    spec = importlib.util.find_spec("meshcat")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    for loc in locations:
        bundle = Path(loc) / "viewer" / "dist" / "main.min.js"
        if bundle.is_file():
            return bundle.read_text(encoding="utf-8")
    raise ImportError(
        "closedchain.view needs the three.js bundle of the 'meshcat' package (only its file is "
        "read, nothing is imported): pip install meshcat (or pip install 'closedchain[view]')"
    )


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def _quaternions(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) → unit quaternions (..., 4) ``(x, y, z, w)``, ``w ≥ 0``."""
    r = np.asarray(r, dtype=np.float64)
    m = r.reshape(-1, 3, 3)
    q = np.empty((m.shape[0], 4))
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    cases = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1).argmax(axis=1)
    for c in range(4):
        s = cases == c
        if not s.any():
            continue
        a = m[s]
        if c == 0:
            t = np.sqrt(1.0 + tr[s]) * 2.0
            q[s] = np.stack([(a[:, 2, 1] - a[:, 1, 2]) / t, (a[:, 0, 2] - a[:, 2, 0]) / t, (a[:, 1, 0] - a[:, 0, 1]) / t, 0.25 * t], 1)
        elif c == 1:
            t = np.sqrt(1.0 + a[:, 0, 0] - a[:, 1, 1] - a[:, 2, 2]) * 2.0
            q[s] = np.stack([0.25 * t, (a[:, 0, 1] + a[:, 1, 0]) / t, (a[:, 0, 2] + a[:, 2, 0]) / t, (a[:, 2, 1] - a[:, 1, 2]) / t], 1)
        elif c == 2:
            t = np.sqrt(1.0 + a[:, 1, 1] - a[:, 0, 0] - a[:, 2, 2]) * 2.0
            q[s] = np.stack([(a[:, 0, 1] + a[:, 1, 0]) / t, 0.25 * t, (a[:, 1, 2] + a[:, 2, 1]) / t, (a[:, 0, 2] - a[:, 2, 0]) / t], 1)
        else:
            t = np.sqrt(1.0 + a[:, 2, 2] - a[:, 0, 0] - a[:, 1, 1]) * 2.0
            q[s] = np.stack([(a[:, 0, 2] + a[:, 2, 0]) / t, (a[:, 1, 2] + a[:, 2, 1]) / t, 0.25 * t, (a[:, 1, 0] - a[:, 0, 1]) / t], 1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q.reshape(*r.shape[:-2], 4)


def _frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """The samples shown: the one nearest to each 1/fps instant from the first to the last
    sample (and the last one), or every sample when they are sparser than that."""
    if t.size <= 1:
        return np.arange(t.size)
    span = float(t[-1] - t[0])
    n = int(math.floor(span * fps + 1e-9)) + 1
    if n >= t.size:
        return np.arange(t.size)
    wanted = t[0] + np.arange(n) / fps
    idx = np.clip(np.searchsorted(t, wanted), 1, t.size - 1)
    idx = np.where(np.abs(t[idx - 1] - wanted) <= np.abs(t[idx] - wanted), idx - 1, idx)
    if idx[-1] != t.size - 1:
        idx = np.append(idx, t.size - 1)
    return idx


def _arm_urdf(arm: Any, urdfs: Dict[str, str]) -> Tuple[str, str]:
    """The (file name, text) of the scenario's URDF that defines ``arm``: its robot name, base
    and tip links and every joint."""
    for name, text in urdfs.items():
        try:
            v = urdf_visuals(text, name, None)
        except ValueError:
            continue
        joints = set(v.joints)
        if (v.robot == arm.name or not v.robot) and {arm.base_link, arm.tip_link} <= set(v.links) and set(arm.joint_names) <= joints:
            return name, text
    raise ValueError(f"closedchain.view: no URDF of the scenario defines arm '{arm.name}' (base {arm.base_link}, tip {arm.tip_link})")


def _urdf_dir(scenario: Any, name: str, mesh_dir: Optional[Path]) -> Optional[Path]:
    if mesh_dir is not None:
        return mesh_dir
    base = scenario.base_dir
    if base is None:
        return None
    return (Path(base) / name).parent


def _visual_json(v: Visual, link: int, mesh: int) -> Dict[str, Any]:
    return {
        "link": link,
        "kind": v.kind,
        "size": [float(x) for x in v.size],
        # three.js Matrix4.fromArray takes column-major order.
        "origin": [float(x) for x in v.origin.T.ravel()],
        "color": [float(x) for x in v.rgba],
        "mesh": mesh,
    }


class View:
    """A run's replay page: :attr:`html` is the whole self-contained file.

    In Jupyter the object displays inline (an ``<iframe srcdoc>``, which keeps the page's
    scripts apart from the notebook's); :meth:`save` writes the file.
    """

    def __init__(self, page: str, *, frames: int, duration: float, notes: List[str]):
        self.html = page
        self.frames = frames
        self.duration = duration
        self.notes = list(notes)

    def save(self, path: Union[str, "os.PathLike[str]"]) -> Path:
        """Writes the page to ``path`` (UTF-8) and returns the path."""
        p = Path(path)
        p.write_text(self.html, encoding="utf-8")
        return p

    def _repr_html_(self) -> str:
        return (
            f'<iframe srcdoc="{html.escape(self.html, quote=True)}" '
            'style="width:100%;height:560px;border:0" sandbox="allow-scripts"></iframe>'
        )

    def __repr__(self) -> str:
        return f"View(frames={self.frames}, duration={self.duration:g} s, {len(self.html) / 1e6:.2f} MB)"


def view(
    source: Union[SimulationResult, str, "os.PathLike[str]"],
    *,
    fps: float = 30.0,
    title: Optional[str] = None,
    mesh_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> View:
    """The 3-D replay page of a run (see the module documentation).

    Args:
        source: a :class:`SimulationResult` (from :func:`simulate` or :func:`read_log`), or the
            path of an MCAP log (read with :func:`read_log`: the arms come from the scenario in
            its metadata and the URDFs attached to it).
        fps: frames per second of the replay, > 0; the logged samples nearest to each frame
            are shown (every sample when the log is sparser).
        title: the page's title (default: the scenario name).
        mesh_dir: where to look for the URDFs' mesh files (default: the folder of each URDF
            when the scenario was loaded from files; a log's URDFs have none, so give it).
            Meshes not found are named in a note on the page.

    Raises:
        ValueError: a bad ``fps``, an empty result, or one without a scenario (the arms and
            the object cannot be drawn).
        ImportError: the ``meshcat`` package (which ships the three.js bundle) is missing, or
            ``mcap`` for a log.
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps: expected a finite number > 0, got {fps!r}")
    if isinstance(source, SimulationResult):
        result = source
    else:
        from closedchain._log import read_log

        result = read_log(source)
    scenario = result.scenario
    if scenario is None:
        raise ValueError("closedchain.view needs the run's scenario (the arms' URDFs and the object): the result has none")
    if result.samples == 0:
        raise ValueError("closedchain.view: the result has no samples")
    chain = scenario.truth
    if chain.dof != result.q.shape[1]:
        raise ValueError(f"closedchain.view: the scenario has {chain.dof} joints, the result {result.q.shape[1]}")
    three = _three_js()
    md = None if mesh_dir is None else Path(mesh_dir)
    idx = _frame_indices(np.asarray(result.t), float(fps))
    times = np.asarray(result.t)[idx]
    nf = len(idx)
    q = np.asarray(result.q)[idx]
    data: Dict[str, str] = {}
    notes: List[str] = []
    arms_json = []
    meshes: List[np.ndarray] = []
    mesh_of: Dict[int, int] = {}
    points = []
    for a, (arm, off) in enumerate(zip(chain.arms, chain.offsets)):
        name, text = _arm_urdf(arm, scenario.urdfs)
        vis: UrdfVisuals = urdf_visuals(text, name, _urdf_dir(scenario, name, md))
        notes.extend(f"arm {a + 1} ({name}): {n}" for n in vis.notes)
        first = arm.link_poses(q[0, off : off + arm.dof])
        links = [l for l in first if vis.links.get(l)]
        tool = arm.tip_link
        if tool not in links:
            links.append(tool)
        poses = np.empty((nf, len(links), 4, 4))
        for f in range(nf):
            lp = arm.link_poses(q[f, off : off + arm.dof])
            for li, l in enumerate(links):
                poses[f, li] = lp[l]
        visuals = []
        for li, l in enumerate(links):
            for v in vis.links.get(l, []):
                mi = -1
                if v.mesh is not None:
                    key = id(v.mesh)
                    if key not in mesh_of:
                        mesh_of[key] = len(meshes)
                        meshes.append(v.mesh)
                    mi = mesh_of[key]
                visuals.append(_visual_json(v, li, mi))
        pq = np.concatenate([poses[:, :, :3, 3], _quaternions(poses[:, :, :3, :3])], axis=2)
        data[f"arm{a}"] = _b64(pq)
        points.append(poses[:, :, :3, 3].reshape(-1, 3))
        arms_json.append(
            {"name": arm.name, "urdf": name, "links": links, "tool": links.index(tool), "visuals": visuals}
        )
    for mi, m in enumerate(meshes):
        data[f"mesh{mi}"] = _b64(m)
    size = chain.object.box_size
    box = [0.1, 0.1, 0.1] if size is None else [float(x) for x in size]
    obj = np.concatenate([np.asarray(result.object_position)[idx], np.asarray(result.object_orientation)[idx]], axis=1)
    des = np.concatenate([np.asarray(result.desired_position)[idx], np.asarray(result.desired_orientation)[idx]], axis=1)
    data["object"] = _b64(obj)
    data["desired"] = _b64(des)
    points.append(obj[:, :3])
    k = int(np.asarray(result.wrenches).shape[1])
    tools = np.stack(
        [np.frombuffer(base64.b64decode(data[f"arm{a}"]), dtype="<f4").reshape(nf, -1, 7)[:, arms_json[a]["tool"], :3] for a in range(k)],
        axis=1,
    )
    data["tools"] = _b64(tools)
    data["force"] = _b64(np.asarray(result.wrenches)[idx, :, :3] * FORCE_SCALE_M_PER_N)
    data["internal"] = _b64(np.asarray(result.internal_wrenches)[idx, :, :3] * FORCE_SCALE_M_PER_N)
    data["t"] = _b64(times)
    pe = np.asarray(result.pose_error)[idx]
    eps = np.asarray(result.eps)[idx] - np.asarray(result.eps_desired)[idx]
    effort = np.concatenate([a.limits["effort"] for a in chain.arms])
    ok = np.isfinite(effort) & (effort > 0)
    ratio = np.zeros((nf, effort.size))
    ratio[:, ok] = np.abs(np.asarray(result.tau_applied)[idx][:, ok]) / effort[ok]
    scalars = np.stack(
        [
            1e3 * np.linalg.norm(pe[:, :3], axis=1),
            1e3 * np.linalg.norm(pe[:, 3:], axis=1),
            np.linalg.norm(eps, axis=1),
            1e3 * np.asarray(result.grasp_error_m)[idx],
            1e3 * np.asarray(result.grasp_error_rad)[idx],
            ratio.max(axis=1),
            ratio.argmax(axis=1).astype(np.float64),
        ],
        axis=1,
    )
    data["scalars"] = _b64(scalars)
    allp = np.vstack(points)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    lo[2] = min(lo[2], 0.0)
    meta = {
        "title": title if title is not None else str(result.summary.get("name", "") or "closedchain run"),
        "frames": nf,
        "fps": float(fps),
        "k": k,
        "arms": arms_json,
        "meshes": len(meshes),
        "box": box,
        "force_scale": FORCE_SCALE_M_PER_N,
        "axis_length": 0.75 * max(max(box), 0.1),
        "scalars": [{"key": key, "label": label, "unit": unit} for key, label, unit in _SCALARS],
        "joint_names": list(result.joint_names) or [f"joint {j}" for j in range(effort.size)],
        "notes": notes,
        "bounds": [lo.tolist(), hi.tolist()],
    }
    payload = json.dumps({"meta": meta, "data": data}, separators=(",", ":"))
    # Inside <script>: "</" would end it (the base64 alphabet and our names have none but
    # a URDF's names could).
    payload = payload.replace("</", "<\\/")
    page = _TEMPLATE.read_text(encoding="utf-8")
    page = page.replace("__TITLE__", html.escape(meta["title"]))
    page = page.replace("/*__THREE__*/", three.replace("</script", "<\\/script"))
    page = page.replace("/*__DATA__*/null", payload)
    return View(page, frames=nf, duration=float(times[-1] - times[0]), notes=notes)
