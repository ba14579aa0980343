"""Every message of the log's Foxglove topics against Foxglove's own published definitions of
its well-known schemas: the ``foxglove-schemas-protobuf`` package (Foxglove's, on PyPI), whose
message descriptors are the source its JSON schemas are generated from.

A JSON message matches a schema when every key is a field of it, every value has the field's
type (numbers, integers in range, strings, booleans, base64 bytes, enum values, nested messages,
``{sec, nsec}`` times and durations, arrays of these), and every field is present except the
optional scalars (proto3 ``optional``: the fields a JSON schema leaves out of ``required``).

``foxglove.RobotDescription`` is newer than the package's latest release (0.4.0): when a release
ships it, it is used; until then the message is checked for the fields Foxglove documents
(``url``, ``format`` = "urdf", ``data`` = the URDF in base64).
"""

from __future__ import annotations

import base64
import binascii
import importlib
import json
import xml.etree.ElementTree as ET

import pytest

import closedchain as cc

pb = pytest.importorskip("foxglove_schemas_protobuf")
from google.protobuf.descriptor import FieldDescriptor as F  # noqa: E402

WELL_KNOWN = {"/tf": "FrameTransforms", "/scene": "SceneUpdate", "/joints": "JointStates"}
_INTS = {F.TYPE_INT32, F.TYPE_INT64, F.TYPE_SINT32, F.TYPE_SINT64, F.TYPE_SFIXED32, F.TYPE_SFIXED64}
_UINTS = {F.TYPE_UINT32, F.TYPE_UINT64, F.TYPE_FIXED32, F.TYPE_FIXED64}


def descriptor(name: str):
    module = importlib.import_module(f"foxglove_schemas_protobuf.{name}_pb2")
    return getattr(module, name).DESCRIPTOR


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_time(v, path: str, signed: bool) -> None:
    assert isinstance(v, dict) and set(v) == {"sec", "nsec"}, f"{path}: expected {{sec, nsec}}, got {v!r}"
    assert is_int(v["sec"]) and (signed or v["sec"] >= 0), f"{path}.sec: {v['sec']!r}"
    assert is_int(v["nsec"]) and 0 <= v["nsec"] <= 999_999_999, f"{path}.nsec: {v['nsec']!r}"


def check_value(f, v, path: str) -> None:
    if f.type == F.TYPE_MESSAGE:
        full = f.message_type.full_name
        if full == "google.protobuf.Timestamp":
            check_time(v, path, signed=False)
        elif full == "google.protobuf.Duration":
            check_time(v, path, signed=True)
        else:
            check_message(f.message_type, v, path)
    elif f.type in (F.TYPE_DOUBLE, F.TYPE_FLOAT):
        assert isinstance(v, (int, float)) and not isinstance(v, bool), f"{path}: expected a number, got {v!r}"
    elif f.type in _INTS:
        assert is_int(v), f"{path}: expected an integer, got {v!r}"
    elif f.type in _UINTS:
        assert is_int(v) and v >= 0, f"{path}: expected an unsigned integer, got {v!r}"
    elif f.type == F.TYPE_BOOL:
        assert isinstance(v, bool), f"{path}: expected a boolean, got {v!r}"
    elif f.type == F.TYPE_STRING:
        assert isinstance(v, str), f"{path}: expected a string, got {v!r}"
    elif f.type == F.TYPE_BYTES:
        assert isinstance(v, str), f"{path}: expected base64, got {v!r}"
        base64.b64decode(v, validate=True)
    elif f.type == F.TYPE_ENUM:
        assert is_int(v) and v in f.enum_type.values_by_number, f"{path}: {v!r} is not a {f.enum_type.full_name}"
    else:  # pragma: no cover - no other field type in Foxglove's schemas
        raise AssertionError(f"{path}: unexpected field type {f.type}")


def check_message(d, v, path: str) -> None:
    assert isinstance(v, dict), f"{path}: expected an object ({d.full_name}), got {v!r}"
    fields = {f.name: f for f in d.fields}
    for key in v:
        assert key in fields, f"{path}.{key}: not a field of {d.full_name}"
    for f in d.fields:
        repeated = f.is_repeated if hasattr(f, "is_repeated") else f.label == F.LABEL_REPEATED
        optional = not repeated and f.type != F.TYPE_MESSAGE and f.has_presence
        if f.name not in v:
            assert optional, f"{path}: field {f.name} of {d.full_name} is missing"
            continue
        if repeated:
            assert isinstance(v[f.name], list), f"{path}.{f.name}: expected an array"
            for i, x in enumerate(v[f.name]):
                check_value(f, x, f"{path}.{f.name}[{i}]")
        else:
            check_value(f, v[f.name], f"{path}.{f.name}")


@pytest.fixture(scope="module")
def log_messages(tmp_path_factory):
    from mcap.reader import make_reader

    path = tmp_path_factory.mktemp("foxglove") / "run.mcap"
    cc.simulate(cc.load_scenario(), duration=0.5, log=path)
    out = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            out.setdefault(channel.topic, []).append((schema.name, json.loads(message.data)))
    return out


@pytest.mark.parametrize("topic", sorted(WELL_KNOWN))
def test_every_message_matches_foxgloves_definition(log_messages, topic):
    name = WELL_KNOWN[topic]
    d = descriptor(name)
    msgs = log_messages[topic]
    assert len(msgs) == 51  # 0.5 s at 100 Hz: t = 0, 0.01, …, 0.49, and the final instant 0.5
    for i, (schema, m) in enumerate(msgs):
        assert schema == d.full_name == f"foxglove.{name}"
        check_message(d, m, f"{topic}[{i}]")


def test_the_check_refuses_what_foxglove_would_not_read(log_messages):
    """The checker itself: a renamed field, a missing one, a wrong type, a bad time."""
    tf = descriptor("FrameTransforms")
    good = log_messages["/tf"][0][1]
    check_message(tf, good, "tf")
    t0 = good["transforms"][0]
    bad = [
        {"transforms": [{**t0, "parent_frame": t0["parent_frame_id"]}]},
        {"transforms": [{k: x for k, x in t0.items() if k != "rotation"}]},
        {"transforms": [{**t0, "translation": {"x": "1", "y": 0, "z": 0}}]},
        {"transforms": [{**t0, "timestamp": {"sec": 0, "nsec": 1_000_000_000}}]},
    ]
    for b in bad:
        with pytest.raises(AssertionError):
            check_message(tf, b, "tf")
    js = descriptor("JointStates")
    j = log_messages["/joints"][0][1]
    check_message(js, {"timestamp": j["timestamp"], "joints": [{"name": "a"}]}, "joints")  # optional scalars
    with pytest.raises(AssertionError, match="effort_applied"):
        check_message(js, {"timestamp": j["timestamp"], "joints": [{"name": "a", "effort_applied": 1.0}]}, "joints")


def test_robot_descriptions_are_the_arms_urdfs(log_messages):
    try:
        d = descriptor("RobotDescription")
    except ImportError:
        d = None  # not in foxglove-schemas-protobuf ≤ 0.4.0: Foxglove's documented fields
    sc = cc.load_scenario()
    for i, (arm, prefix) in enumerate(zip(sc.truth.arms, ("arm1/", "arm2/"))):
        msgs = log_messages[f"/robot_description/arm{i + 1}"]
        assert len(msgs) == 1
        schema, m = msgs[0]
        assert schema == "foxglove.RobotDescription"
        if d is not None:
            check_message(d, m, f"/robot_description/arm{i + 1}")
        assert set(m) == {"url", "format", "data"} and m["url"] == "" and m["format"] == "urdf"
        try:
            urdf = base64.b64decode(m["data"], validate=True).decode("utf-8")
        except binascii.Error as e:  # pragma: no cover - the assertion below says it
            raise AssertionError(f"data is not base64: {e}") from None
        root = ET.fromstring(urdf)
        assert root.get("name") == arm.name
        links = {link.get("name") for link in root.findall("link")}
        assert all(name.startswith(prefix) for name in links)
        assert {prefix + arm.base_link, prefix + arm.tip_link} <= links
        joints = {j.get("name") for j in root.findall("joint")}
        assert {prefix + j for j in arm.joint_names} <= joints
        # Every frame of /tf for this arm is a link of its description.
        tf = log_messages["/tf"][0][1]
        frames = {t["child_frame_id"] for t in tf["transforms"] if t["child_frame_id"].startswith(prefix)}
        assert frames and frames <= links
    # /joints names the same joints.
    names = [j["name"] for j in log_messages["/joints"][0][1]["joints"]]
    assert names == [f"arm{i + 1}/{j}" for i, a in enumerate(sc.truth.arms) for j in a.joint_names]


def resolve(message, path: str):
    """A Foxglove message path's field (``a.b[3]``) in a decoded message."""
    v = message
    for part in path.split("."):
        name, _, index = part.partition("[")
        v = v[name]
        if index:
            v = v[int(index.rstrip("]"))]
    return v


def test_the_shipped_layout_plots_logged_numbers_and_shows_the_robots(log_messages):
    from conftest import REPO_ROOT

    layout = json.loads((REPO_ROOT / "docs" / "foxglove-layout.json").read_text(encoding="utf-8"))
    panels = layout["configById"]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    three_d = [c for k, c in panels.items() if k.startswith("3D!")]
    assert len(three_d) == 1
    assert {t for t, c in three_d[0]["topics"].items() if c["visible"]} == {
        "/tf",
        "/scene",
        "/joints",
        "/robot_description/arm1",
        "/robot_description/arm2",
    }
    plotted = [p["value"] for k, c in panels.items() if k.startswith("Plot!") for p in c["paths"]]
    # The plots the README lists.
    for path in (
        "/object.error_position_m",
        "/object.error_rotation_rad",
        "/wrenches.eps_error_norm",
        "/wrenches.eps[0]",
        "/wrenches.eps_desired[0]",
        "/wrenches.grasp1_force_norm",
        "/wrenches.grasp2_force_norm",
        "/joint_states.effort_applied[0]",
        "/diagnostics.grasp_error_m",
        "/diagnostics.energy_balance",
        "/diagnostics.schur_condition",
    ):
        assert path in plotted, path
    for path in plotted:
        topic, _, field = path[1:].partition(".")
        _, message = log_messages["/" + topic][-1]
        v = resolve(message, field)
        assert isinstance(v, (int, float)) and not isinstance(v, bool), f"{path}: {v!r} is not a number"
