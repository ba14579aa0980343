"""Real robot files and hostile ones (issue 13).

The corpus: every URDF of the ``example-robot-data`` PyPI package, read with a sensible tip (the
last link of the chain with the most movable joints). Each must load with the default policy,
or fail only for a reason that is real and said as such:

- a moving body with a non-physical inertia (refused by default with the numbers): it then
  loads with ``inertia="fix"`` and with ``inertia="warn"``, each with a ``UserWarning``;
- an unsupported feature on the base → tip path (a mimic joint; a floating, planar or spherical
  joint): the arm up to the link before that joint then loads;
- no arm at all: a file without links, or without a movable joint (a drone's frame).

Also: a 20,000-deep nesting is a ``ModelError``, not a crashed interpreter.
"""

from __future__ import annotations

import collections
import importlib.metadata
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import pytest

import closedchain as cc


def corpus() -> List[Path]:
    files = importlib.metadata.files("example-robot-data") or []
    return sorted(Path(f.locate()) for f in files if str(f).endswith(".urdf"))


CORPUS = corpus()
ROBOTS = Path(CORPUS[0]).parents[2] if CORPUS else Path(".")

# Files the issue names as refused before over links that never move (a fixed base, links
# welded to it): each must load with the default policy.
# pr2's longest chain ends in a gripper finger behind a mimic joint: its palm is the end effector.
NAMED = {"anymal.urdf": None, "b1.urdf": None, "go1.urdf": None, "hyq_no_sensors.urdf": None, "tiago.urdf": None}
NAMED_TIPS = {"pr2.urdf": "r_gripper_palm_link"}


class Tree:
    """The joint tree of a URDF, enough to choose a tip: joint (type, parent, mimic) per child."""

    def __init__(self, path: Path) -> None:
        root = ET.parse(path).getroot()
        self.links = [link.get("name") for link in root.findall("link")]
        self.parent: Dict[str, Tuple[str, str, str, bool]] = {}  # child → (joint, type, parent, mimic)
        self.children: Dict[str, List[str]] = collections.defaultdict(list)
        for j in root.findall("joint"):
            p, c = j.find("parent").get("link"), j.find("child").get("link")
            self.parent[c] = (j.get("name"), j.get("type"), p, j.find("mimic") is not None)
            self.children[p].append(c)

    def tip(self) -> Optional[str]:
        """The leaf with the most movable joints from the root (then the deepest, then the first)."""
        roots = [link for link in self.links if link not in self.parent]
        if not roots:
            return None
        best, stack = None, [(roots[0], 0, 0)]
        order = {name: i for i, name in enumerate(self.links)}
        while stack:
            link, movable, depth = stack.pop()
            if not self.children[link]:
                key = (movable, depth, -order[link])
                if best is None or key > best[0]:
                    best = (key, link)
            for c in self.children[link]:
                stack.append((c, movable + (self.parent[c][1] != "fixed"), depth + 1))
        return best[1] if best else None

    def parent_link_of(self, joint: str) -> str:
        return next(p for (j, _, p, _) in self.parent.values() if j == joint)


def classify(path: Path) -> Tuple[str, str]:
    """Loads `path` with its tip; returns (outcome, detail) after checking the outcome is one of
    those the module doc allows."""
    tree = Tree(path)
    tip = tree.tip()
    if tip is None:
        with pytest.raises(cc.ModelError, match=r"has no links"):
            cc.Arm.from_urdf(path, "any")
        return "no arm", "no links"
    message = ""
    for _ in range(4):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # the default policy never warns
                arm = cc.Arm.from_urdf(path, tip, inertia="fix" if message else "refuse")
            if message:  # loaded once the unphysical inertia is fixed: classified below
                break
            assert arm.dof >= 1 and arm.warnings == []
            return "loads", f"{tip}, {arm.dof} dof"
        except UserWarning:
            break
        except cc.ModelError as e:
            leaf = re.search(r"joint '([^']+)': moves no mass or inertia \(massless movable leaf\)", str(e))
            if not leaf:
                message = message or str(e)
                if not ("triangle inequality" in message or "not positive semi-definite" in message):
                    break
                continue
            # A gripper joint whose link has no mass: the sensible tip is the link before it.
            tip = tree.parent_link_of(leaf.group(1))
    assert message.startswith(str(path)), message
    if "triangle inequality" in message or "not positive semi-definite" in message:
        assert re.search(r"principal moments -?\d", message), message
        for policy in ("fix", "warn"):
            with pytest.warns(UserWarning, match=policy):
                arm = cc.Arm.from_urdf(path, tip, inertia=policy)
            assert arm.warnings and all(policy in w for w in arm.warnings)
        return "inertia", message.split(": ", 2)[1]
    unsupported = re.search(r"joint '([^']+)': is (a mimic joint|floating|planar|spherical)", message)
    if unsupported:
        assert "unsupported" in message, message
        # The arm up to the link before that joint is fine (or is no arm: nothing movable
        # before it, or its last joint moves no mass, e.g. romeo's hand joint moves only the
        # mimicking fingers).
        shorter = tree.parent_link_of(unsupported.group(1))
        try:
            cc.Arm.from_urdf(path, shorter, inertia="fix")
        except cc.ModelError as e2:
            assert "without any movable joint" in str(e2) or "massless movable leaf" in str(e2), str(e2)
        return "unsupported", f"{unsupported.group(2)} '{unsupported.group(1)}'"
    assert "without any movable joint" in message, f"refused for no good reason: {message}"
    return "no arm", "no movable joint"


@pytest.mark.skipif(not CORPUS, reason="example-robot-data is not installed")
def test_every_example_robot_data_urdf_loads_or_fails_for_a_real_reason():
    outcomes = collections.Counter()
    details = []
    for path in CORPUS:
        outcome, detail = classify(path)
        outcomes[outcome] += 1
        details.append(f"{outcome:12} {path.relative_to(ROBOTS)}: {detail}")
    print("\n".join(details))
    print(dict(outcomes))
    assert len(CORPUS) >= 60
    # Most are arms and legs that simply load.
    assert outcomes["loads"] >= 0.75 * len(CORPUS), outcomes
    for name in NAMED:
        path = next(p for p in CORPUS if p.name == name)
        assert classify(path)[0] == "loads", name
    for name, tip in NAMED_TIPS.items():
        path = next(p for p in CORPUS if p.name == name)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert cc.Arm.from_urdf(path, tip).dof >= 7


@pytest.mark.skipif(not CORPUS, reason="example-robot-data is not installed")
def test_a_body_with_an_unphysical_inertia_is_refused_with_its_numbers_then_fixed():
    path = next(p for p in CORPUS if p.name == "romeo_small.urdf")
    with pytest.raises(cc.ModelError, match=r"romeo_small\.urdf:\d+: link 'RShoulderYawLink' <inertial>: inertia violates the triangle inequality \(principal moments"):
        cc.Arm.from_urdf(path, "r_gripper")
    with pytest.warns(UserWarning, match="nearest physical inertia"):
        fixed = cc.Arm.from_urdf(path, "r_gripper", inertia="fix")
    with pytest.warns(UserWarning, match="accepted as it is"):
        kept = cc.Arm.from_urdf(path, "r_gripper", inertia="warn")
    q = [0.1] * fixed.dof
    # Only that one body changed: the mass matrices differ, but little.
    d_fixed, d_kept = fixed.crba(q), kept.crba(q)
    assert 0 < abs(d_fixed - d_kept).max() < 1e-2 * abs(d_kept).max()
    with pytest.raises(ValueError, match="inertia: 'balance' is not an inertia policy"):
        cc.Arm.from_urdf(path, "r_gripper", inertia="balance")


def test_deep_nesting_is_a_model_error_not_a_crash(tmp_path):
    deep = "<robot name='d'>" + "<x>" * 20000 + "</x>" * 20000 + "<link name='a'/></robot>"
    with pytest.raises(cc.ModelError, match=r"^<string>:1: document: nests elements more than 256 deep"):
        cc.Arm.from_urdf_string(deep, "a")
    path = tmp_path / "deep.urdf"
    path.write_text(deep)
    with pytest.raises(cc.ModelError, match=r"deep\.urdf:1: document: nests elements"):
        cc.Arm.from_urdf(path, "a")
    with pytest.raises(cc.ModelError, match=r"/dev/zero: file: cannot be read: it is not a regular file"):
        cc.Arm.from_urdf("/dev/zero", "a")


def test_an_overflowing_result_is_a_value_error_naming_it(panda_path):
    arm = cc.Arm.from_urdf(panda_path, "panda_hand_tcp")
    with pytest.raises(ValueError, match=r"^rnea: tau is not finite although every input was"):
        arm.rnea([0.1] * 7, [1e200] * 7, [0.0] * 7)
