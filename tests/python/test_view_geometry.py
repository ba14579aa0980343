"""The viewer's geometry (no browser): URDF visuals (box, cylinder, sphere, meshes), mesh files
read from STL (binary and ASCII), OBJ and DAE, meshes found next to the URDF and embedded in the
page, a clear note for those that are not, and the frames resampled to ``fps``."""

from __future__ import annotations

import base64
import json
import re
import struct

import numpy as np
import pytest

import closedchain as cc
from closedchain._urdf_visuals import read_mesh, urdf_visuals
from closedchain.view import _frame_indices, _quaternions
from conftest import MODELS_DIR, REPO_ROOT, rot_rpy

TRIANGLE = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0]], dtype=np.float32)


def binary_stl(tris: np.ndarray) -> bytes:
    out = bytearray(80) + struct.pack("<I", len(tris) // 3)
    for t in tris.reshape(-1, 3, 3):
        out += struct.pack("<3f", 0, 0, 1) + t.astype("<f4").tobytes() + b"\0\0"
    return bytes(out)


def page_data(v: cc.View):
    m = re.search(r"const RUN = (\{.*?\});\n", v.html)
    assert m, "no data in the page"
    run = json.loads(m.group(1).replace("<\\/", "</"))
    arrays = {k: np.frombuffer(base64.b64decode(s), dtype="<f4") for k, s in run["data"].items()}
    return run["meta"], arrays


def test_meshes_are_read_from_stl_obj_and_dae(tmp_path):
    (tmp_path / "a.stl").write_bytes(binary_stl(TRIANGLE))
    np.testing.assert_array_equal(read_mesh(tmp_path / "a.stl"), TRIANGLE)
    (tmp_path / "b.stl").write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 2 0\nendloop\nendfacet\nendsolid x\n")
    np.testing.assert_array_equal(read_mesh(tmp_path / "b.stl"), TRIANGLE)
    (tmp_path / "c.obj").write_text("# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    quad = read_mesh(tmp_path / "c.obj")
    np.testing.assert_array_equal(quad, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0], [1, 1, 0], [0, 1, 0]])
    dae = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="0.001"/></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1000 0 0 0 2000 0</float_array></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><input semantic="NORMAL" source="#n" offset="1"/><p>0 0 1 0 2 0</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node><matrix>1 0 0 0 0 1 0 0 0 0 1 5000 0 0 0 1</matrix><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
</COLLADA>"""
    (tmp_path / "d.dae").write_text(dae)
    np.testing.assert_allclose(read_mesh(tmp_path / "d.dae"), TRIANGLE + np.float32([0, 0, 5]), atol=1e-6)
    (tmp_path / "e.ply").write_text("ply")
    with pytest.raises(ValueError, match=r"e\.ply: mesh format \.ply is not supported"):
        read_mesh(tmp_path / "e.ply")
    (tmp_path / "f.obj").write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match=r"f\.obj: cannot read the mesh: line 2"):
        read_mesh(tmp_path / "f.obj")


def test_urdf_visuals_of_the_shipped_models():
    v = urdf_visuals((MODELS_DIR / "ur5.urdf").read_text(), "ur5.urdf", MODELS_DIR)
    assert v.robot == "ur5" and v.notes == []
    kinds = {x.kind for vs in v.links.values() for x in vs}
    assert kinds == {"cylinder"}
    base = v.links["base_link"][0]
    assert base.size == (0.075, 0.08)
    np.testing.assert_allclose(base.origin[:3, 3], [0, 0, 0.04])
    assert base.rgba == (0.7, 0.7, 0.7, 1.0)  # the named material ur_grey
    p = urdf_visuals((MODELS_DIR / "panda.urdf").read_text(), "panda.urdf", MODELS_DIR)
    assert {x.kind for vs in p.links.values() for x in vs} == {"cylinder", "box"}
    with pytest.raises(ValueError, match=r"x\.urdf: link 'l' <visual> 1 <box size>: expected 3 finite numbers, got .1 2."):
        urdf_visuals('<robot name="r"><link name="l"><visual><geometry><box size="1 2"/></geometry></visual></link></robot>', "x.urdf", None)


def mesh_scenario(tmp_path, with_mesh_file: bool):
    """The default scenario with the UR5's forearm cylinder replaced by an STL mesh (and a
    sphere added to its wrist), the URDF copied to tmp_path."""
    urdf = (MODELS_DIR / "ur5.urdf").read_text()
    forearm = re.search(r'(<link name="forearm_link">.*?)<geometry><cylinder radius="[^"]+" length="[^"]+"/></geometry>', urdf, re.S)
    assert forearm
    urdf = urdf[: forearm.end(1)] + '<geometry><mesh filename="package://ur5/meshes/forearm.stl" scale="0.5 0.5 0.5"/></geometry>' + urdf[forearm.end() :]
    wrist = urdf.index('<link name="wrist_3_link">')
    at = urdf.index("<visual>", wrist)  # next to its other visuals (urdf-rs wants them together)
    urdf = urdf[:at] + '<visual><geometry><sphere radius="0.03"/></geometry></visual>' + urdf[at:]
    (tmp_path / "ur5.urdf").write_text(urdf)
    (tmp_path / "panda.urdf").write_text((MODELS_DIR / "panda.urdf").read_text())
    if with_mesh_file:
        (tmp_path / "meshes").mkdir()
        (tmp_path / "meshes" / "forearm.stl").write_bytes(binary_stl(TRIANGLE))
    text = (REPO_ROOT / "scenarios" / "default.toml").read_text().replace("../models/", "")
    return cc.load_scenario_string(text, base_dir=tmp_path)


def test_a_mesh_next_to_the_urdf_is_embedded_and_a_missing_one_is_noted(tmp_path):
    sc = mesh_scenario(tmp_path, with_mesh_file=True)
    r = cc.simulate(sc, duration=0.2)
    v = cc.view(r, fps=10)
    meta, arrays = page_data(v)
    assert v.notes == [] and meta["notes"] == []
    assert meta["meshes"] == 1
    np.testing.assert_array_equal(arrays["mesh0"].reshape(-1, 3), TRIANGLE * 0.5)
    kinds = [x["kind"] for x in meta["arms"][0]["visuals"]]
    assert "mesh" in kinds and "sphere" in kinds and "cylinder" in kinds

    missing = tmp_path.parent / (tmp_path.name + "-no-meshes")  # not below tmp_path: its parents are searched
    missing.mkdir()
    sc2 = mesh_scenario(missing, with_mesh_file=False)
    v2 = cc.view(cc.simulate(sc2, duration=0.2), fps=10)
    meta2, _ = page_data(v2)
    assert meta2["meshes"] == 0
    assert len(v2.notes) == 1 and "forearm_link" in v2.notes[0] and "package://ur5/meshes/forearm.stl" in v2.notes[0]
    assert "not found" in v2.notes[0] and meta2["notes"] == v2.notes
    assert 'id="notes"' in v2.html  # the page shows them (in the #notes panel)
    # Given the folder, it is found again.
    v3 = cc.view(cc.simulate(sc2, duration=0.2), fps=10, mesh_dir=tmp_path)
    assert v3.notes == []


def test_the_page_holds_forward_kinematics_at_the_resampled_frames(tmp_path):
    r = cc.simulate(cc.load_scenario(), duration=1.0)
    v = cc.view(r, fps=20)
    meta, arrays = page_data(v)
    idx = _frame_indices(r.t, 20.0)
    assert meta["frames"] == v.frames == len(idx) == 21
    np.testing.assert_allclose(arrays["t"], r.t[idx], atol=1e-6)
    chain = r.scenario.truth
    for a, (arm, off) in enumerate(zip(chain.arms, chain.offsets)):
        links = meta["arms"][a]["links"]
        poses = arrays[f"arm{a}"].reshape(len(idx), len(links), 7)
        for f in (0, 7, len(idx) - 1):
            lp = arm.link_poses(r.q[idx[f], off : off + arm.dof])
            for li, link in enumerate(links):
                np.testing.assert_allclose(poses[f, li, :3], lp[link][:3, 3], atol=1e-6)
                x, y, z, w = poses[f, li, 3:]
                rot = np.array(
                    [
                        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                    ]
                )
                np.testing.assert_allclose(rot, lp[link][:3, :3], atol=1e-6)
    np.testing.assert_allclose(arrays["force"].reshape(len(idx), 2, 3), r.wrenches[idx, :, :3] * 0.01, rtol=1e-6, atol=1e-6)


def test_frames_are_resampled_to_fps():
    t = np.arange(601) / 100.0  # 6 s at 100 Hz
    idx = _frame_indices(t, 30.0)
    assert len(idx) == 181 and idx[0] == 0 and idx[-1] == 600
    np.testing.assert_allclose(t[idx], np.round(np.arange(181) / 30.0, 2), atol=0.005 + 1e-12)
    assert list(_frame_indices(t, 1000.0)) == list(range(601))  # sparser log: every sample
    assert list(_frame_indices(t[:1], 30.0)) == [0]
    idx = _frame_indices(t[:101], 4.0)  # 1 s: 0, 0.25, …, 1
    assert list(idx) == [0, 25, 50, 75, 100]


def test_quaternions_round_trip_every_branch():
    rng = np.random.default_rng(3)
    rots = [rot_rpy(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(200)]
    rots += [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]), np.eye(3)]
    q = _quaternions(np.array(rots))
    assert (q[:, 3] >= 0).all()
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    for r, (x, y, z, w) in zip(rots, q):
        back = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(back, r, atol=1e-12)
