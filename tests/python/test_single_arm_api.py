"""The Python surface of closedchain.Arm: argument checks and their messages, array layouts,
errors for bad URDFs, properties, and that the binding passes arguments where they belong."""

from __future__ import annotations

import ast
import re
import threading
from pathlib import Path

import numpy as np
import pytest

import closedchain as cc

PANDA_LINKS = [
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_link8",
    "panda_hand",
    "panda_hand_tcp",
]


@pytest.fixture(scope="module")
def panda(panda_path) -> cc.Arm:
    return cc.Arm.from_urdf(panda_path, "panda_hand_tcp")


@pytest.fixture(scope="module")
def q7() -> np.ndarray:
    return np.array([0.1, -0.4, 0.3, -1.8, 0.2, 1.4, -0.6])


# --------------------------------------------------------------------------------------------
# The package


def test_package_exports_its_public_names():
    assert set(cc.__all__) == {
        "Arm",
        "ChainMatrices",
        "ClosedChain",
        "ClosedChainError",
        "Contact",
        "Controller",
        "Distribution",
        "DynamicsBatch",
        "DynamicsError",
        "DynamicsDerivatives",
        "DynamicsResult",
        "Gains",
        "LogIncompleteWarning",
        "MinimumJerk",
        "ModelError",
        "OptimalDistributionResult",
        "RigidObject",
        "Scenario",
        "SimulationError",
        "SimulationResult",
        "Simulator",
        "View",
        "__version__",
        "load_scenario",
        "load_scenario_string",
        "plot",
        "plot_frame",
        "read_log",
        "scenario_from_log",
        "simulate",
        "simulate_many",
        "view",
    }
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", cc.__version__)
    assert issubclass(cc.ModelError, cc.ClosedChainError)
    assert issubclass(cc.ClosedChainError, Exception)
    assert cc.ModelError.__module__ == "closedchain"


def test_stubs_name_exactly_the_public_members_of_arm():
    pkg = Path(cc.__file__).parent
    assert (pkg / "py.typed").exists()
    tree = ast.parse((pkg / "_native.pyi").read_text())
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    assert {"Arm", "ClosedChainError", "ModelError"} <= set(classes)
    in_stub = {n.name for n in classes["Arm"].body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
    at_runtime = {n for n in dir(cc.Arm) if not n.startswith("_")}
    assert in_stub == at_runtime


def test_stubs_document_every_method():
    pkg = Path(cc.__file__).parent
    stub = (pkg / "_native.pyi").read_text()
    for name in [
        "def from_urdf(", "def from_urdf_string(", "def rnea(", "def nle(", "def gravity_torques(",
        "def crba(", "def jacobian(", "def jdot_qdot(", "def tool_pose(", "def link_poses(",
        "def kinetic_energy(", "def potential_energy(", "def dof(", "def joint_names(", "def limits(",
        "def name(", "def base_link(", "def tip_link(", "def base_pose(", "def gravity_vector(", "def gravity(", "def total_mass(",
    ]:
        assert name in stub, name
        assert hasattr(cc.Arm, name[4:-1]), name


# --------------------------------------------------------------------------------------------
# Properties


def test_properties_describe_the_panda(panda: cc.Arm):
    assert panda.dof == 7
    assert panda.name == "panda"
    assert panda.base_link == "panda_link0"
    assert panda.tip_link == "panda_hand_tcp"
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert isinstance(panda.joint_names, list)
    np.testing.assert_array_equal(panda.gravity_vector, [0.0, 0.0, -9.81])
    assert panda.gravity_vector.shape == (3,) and panda.gravity_vector.dtype == np.float64
    q = np.linspace(-1.0, 1.0, 7)
    np.testing.assert_array_equal(panda.gravity(q), panda.gravity_torques(q))
    np.testing.assert_array_equal(panda.base_pose, np.eye(4))
    # Links 1-7 (16.062132 kg) and the hand (0.73 kg), per the file's header.
    assert panda.total_mass == pytest.approx(16.792132, abs=1e-12)


def test_limits_are_arrays_from_the_urdf(panda: cc.Arm):
    lim = panda.limits
    assert set(lim) == {"lower", "upper", "velocity", "effort"}
    for v in lim.values():
        assert isinstance(v, np.ndarray) and v.shape == (7,) and v.dtype == np.float64
    np.testing.assert_array_equal(lim["lower"], [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_array_equal(lim["upper"], [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_array_equal(lim["velocity"], [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(lim["effort"], [87.0] * 4 + [12.0] * 3)


def test_continuous_joint_has_infinite_position_limits(urdf_dir):
    arm = cc.Arm.from_urdf(urdf_dir / "prismatic.urdf", "tool")
    k = arm.joint_names.index("j3")  # continuous
    assert arm.limits["lower"][k] == -np.inf and arm.limits["upper"][k] == np.inf


def test_locked_path_joint_leaves_the_coordinates(panda_path):
    arm = cc.Arm.from_urdf(panda_path, "panda_hand_tcp", locked_joints={"panda_joint4": -1.2})
    assert arm.dof == 6
    assert "panda_joint4" not in arm.joint_names
    assert arm.limits["lower"].shape == (6,)


def test_repr_shows_name_dof_base_and_tip(panda: cc.Arm):
    assert repr(panda) == "Arm(name='panda', dof=7, base_link='panda_link0', tip_link='panda_hand_tcp')"


def test_base_link_and_pose_are_kept(urdf_dir):
    x = np.eye(4)
    x[:3, 3] = (0.5, -0.2, 0.1)
    arm = cc.Arm.from_urdf(urdf_dir / "two_arm_one_file.urdf", "right_tool", base_link="right_base", base_pose=x)
    assert arm.base_link == "right_base"
    assert arm.tip_link == "right_tool"
    np.testing.assert_array_equal(arm.base_pose, x)
    np.testing.assert_array_equal(arm.link_poses(np.zeros(arm.dof))["right_base"], x)


# --------------------------------------------------------------------------------------------
# link_poses


def test_link_poses_cover_every_link(panda: cc.Arm, q7):
    poses = panda.link_poses(q7)
    assert list(poses) == PANDA_LINKS
    for x in poses.values():
        assert x.shape == (4, 4) and x.dtype == np.float64
        np.testing.assert_array_equal(x[3], [0, 0, 0, 1])
    np.testing.assert_array_equal(poses["panda_hand_tcp"], panda.tool_pose(q7))
    np.testing.assert_array_equal(poses["panda_link0"], np.eye(4))


def test_link_poses_include_locked_branches(urdf_dir):
    arm = cc.Arm.from_urdf(urdf_dir / "two_arm_one_file.urdf", "left_tool", base_link="world")
    keys = set(arm.link_poses(np.zeros(arm.dof)))
    assert {"world", "left_base", "left_tool", "right_base", "right_link6", "right_tool"} <= keys
    assert arm.joint_names == [f"left_joint{i}" for i in range(1, 7)]


# --------------------------------------------------------------------------------------------
# Shapes and types of results


def test_results_are_fresh_float64_arrays_of_the_documented_shapes(panda: cc.Arm, q7):
    qd = np.linspace(-1, 1, 7)
    shapes = {
        "rnea": (panda.rnea(q7, qd, qd), (7,)),
        "rnea_f": (panda.rnea(q7, qd, qd, np.ones(6)), (7,)),
        "nle": (panda.nle(q7, qd), (7,)),
        "gravity_torques": (panda.gravity_torques(q7), (7,)),
        "crba": (panda.crba(q7), (7, 7)),
        "jacobian": (panda.jacobian(q7), (6, 7)),
        "jdot_qdot": (panda.jdot_qdot(q7, qd), (6,)),
        "tool_pose": (panda.tool_pose(q7), (4, 4)),
    }
    for name, (x, shape) in shapes.items():
        assert isinstance(x, np.ndarray), name
        assert x.shape == shape and x.dtype == np.float64, name
        assert x.flags.c_contiguous and x.flags.writeable, name
    assert isinstance(panda.kinetic_energy(q7, qd), float)
    assert isinstance(panda.potential_energy(q7), float)
    j = panda.jacobian(q7)
    j[:] = 0.0
    assert np.abs(panda.jacobian(q7)).max() > 0.1  # a result is a copy, not a view of the workspace


def test_arguments_land_in_their_places(panda: cc.Arm, q7):
    """τ(q, 0, q̈) − τ(q, 0, 0) = D q̈; T = ½ q̇ᵀ D q̇; nle = rnea(q, q̇, 0); J f enters as +Jᵀ f."""
    rng = np.random.default_rng(0)
    qd, qdd, f = rng.normal(size=7), rng.normal(size=7), rng.normal(size=6)
    z = np.zeros(7)
    d = panda.crba(q7)
    np.testing.assert_allclose(panda.rnea(q7, z, qdd) - panda.rnea(q7, z, z), d @ qdd, atol=1e-12)
    np.testing.assert_allclose(panda.nle(q7, qd), panda.rnea(q7, qd, z), atol=1e-12)
    np.testing.assert_allclose(panda.gravity_torques(q7), panda.rnea(q7, z, z), atol=1e-12)
    np.testing.assert_allclose(panda.kinetic_energy(q7, qd), 0.5 * qd @ d @ qd, rtol=1e-12)
    np.testing.assert_allclose(
        panda.rnea(q7, qd, qdd, f), panda.rnea(q7, qd, qdd) + panda.jacobian(q7).T @ f, atol=1e-11
    )


# --------------------------------------------------------------------------------------------
# Input layouts


def test_any_float64_convertible_layout_gives_the_same_answer(panda: cc.Arm, q7):
    ref = panda.rnea(q7, q7, q7)
    big = np.zeros((7, 3), order="F")
    big[:, 1] = q7
    strided = np.zeros(14)
    strided[::2] = q7
    layouts = {
        "list": list(q7),
        "tuple": tuple(q7),
        "F-ordered column of a 2-D array": big[:, 1],
        "C-ordered column (strided)": np.ascontiguousarray(big)[:, 1],
        "every other element": strided[::2],
        "reversed": q7[::-1].copy()[::-1],
        "read-only": np.frombuffer(q7.tobytes(), dtype=np.float64),
    }
    for name, x in layouts.items():
        np.testing.assert_array_equal(panda.rnea(x, x, x), ref, err_msg=name)
    # Integer and float32 inputs are converted.
    np.testing.assert_array_equal(panda.gravity_torques(np.arange(7)), panda.gravity_torques(np.arange(7.0)))
    x32 = q7.astype(np.float32)
    np.testing.assert_array_equal(panda.gravity_torques(x32), panda.gravity_torques(x32.astype(np.float64)))


def test_base_pose_accepts_f_ordered_and_strided_arrays(panda_path):
    x = np.eye(4)
    c, s = np.cos(0.7), np.sin(0.7)
    x[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    x[:3, 3] = (0.3, -0.1, 0.8)
    big = np.zeros((8, 8))
    big[::2, ::2] = x
    q = np.full(7, 0.2)
    ref = cc.Arm.from_urdf(panda_path, "panda_hand_tcp", base_pose=x).tool_pose(q)
    for name, b in {"F": np.asfortranarray(x), "strided": big[::2, ::2], "nested list": x.tolist()}.items():
        got = cc.Arm.from_urdf(panda_path, "panda_hand_tcp", base_pose=b).tool_pose(q)
        np.testing.assert_array_equal(got, ref, err_msg=name)
    assert not np.allclose(ref, cc.Arm.from_urdf(panda_path, "panda_hand_tcp").tool_pose(q))


# --------------------------------------------------------------------------------------------
# Argument errors


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda a, q: a.gravity_torques(q[:6]), "q: expected length 7, got 6"),
        (lambda a, q: a.crba(np.zeros(8)), "q: expected length 7, got 8"),
        (lambda a, q: a.nle(q, np.zeros(5)), "qd: expected length 7, got 5"),
        (lambda a, q: a.rnea(q, q, np.zeros(3)), "qdd: expected length 7, got 3"),
        (lambda a, q: a.rnea(q, q, q, np.zeros(5)), "f_tool: expected length 6, got 5"),
        (lambda a, q: a.jdot_qdot(q, []), "qd: expected length 7, got 0"),
        (lambda a, q: a.kinetic_energy(q, q[:2]), "qd: expected length 7, got 2"),
        (lambda a, q: a.potential_energy(np.zeros(1)), "q: expected length 7, got 1"),
    ],
)
def test_wrong_length_says_expected_and_got(panda, q7, call, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        call(panda, q7)


@pytest.mark.parametrize(
    "bad, got",
    [
        (np.zeros((1, 7)), "(1, 7)"),
        (np.zeros((7, 1)), "(7, 1)"),
        (np.zeros((2, 7)), "(2, 7)"),
        (np.float64(0.3), "()"),
        (0.3, "()"),
    ],
)
def test_wrong_shape_says_expected_and_got(panda, bad, got):
    for call in (panda.jacobian, panda.tool_pose, panda.link_poses):
        with pytest.raises(ValueError, match=re.escape(f"q: expected shape (7,), got {got}")):
            call(bad)


@pytest.mark.parametrize("value, shown", [(np.nan, "NaN"), (np.inf, "inf"), (-np.inf, "-inf")])
def test_non_finite_entries_are_rejected_with_their_index(panda, q7, value, shown):
    q = q7.copy()
    q[3] = value
    with pytest.raises(ValueError, match=rf"^q\[3\] is {shown}; every entry must be finite$"):
        panda.crba(q)
    qd = np.zeros(7)
    qd[6] = value
    with pytest.raises(ValueError, match=r"^qd\[6\] is "):
        panda.rnea(q7, qd, np.zeros(7))
    with pytest.raises(ValueError, match=r"^qdd\[6\] is "):
        panda.rnea(q7, np.zeros(7), qd)
    f = np.zeros(6)
    f[0] = value
    with pytest.raises(ValueError, match=r"^f_tool\[0\] is "):
        panda.rnea(q7, np.zeros(7), np.zeros(7), f)


def test_unconvertible_input_names_the_argument(panda):
    with pytest.raises(ValueError, match=r"^q: expected an array-like of float64, got 'str'"):
        panda.gravity_torques("abcdefg")
    with pytest.raises(ValueError, match=r"^qd: "):
        panda.nle(np.zeros(7), [[1.0, 2.0], [3.0]])  # ragged
    with pytest.raises(TypeError, match=r"^q: "):
        panda.gravity_torques({"a": 1})


@pytest.mark.parametrize(
    "pose, message",
    [
        (np.eye(3), "base_pose: expected shape (4, 4), got (3, 3)"),
        (np.eye(4).ravel(), "base_pose: expected shape (4, 4), got (16,)"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), "base_pose: expected a rigid transform"),
        (np.diag([-1.0, 1.0, 1.0, 1.0]), "base_pose: expected a rigid transform"),
        (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0.1, 0, 1.0]]), "last row [0, 0, 0, 1]"),
        (np.where(np.eye(4) > 0, 1.0, np.nan), "base_pose[0, 1] is NaN; every entry must be finite"),
    ],
)
def test_bad_base_pose_is_a_value_error(panda_path, pose, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        cc.Arm.from_urdf(panda_path, "panda_hand_tcp", base_pose=pose)


def test_bad_locked_joints(panda_path, urdf_dir):
    with pytest.raises(ValueError, match=re.escape("locked_joints['finger_joint1'] is NaN; it must be finite")):
        cc.Arm.from_urdf(urdf_dir / "side_branch.urdf", "tool", locked_joints={"finger_joint1": float("nan")})
    with pytest.raises(TypeError, match=re.escape("locked_joints['finger_joint1']: expected a float, got 'x'")):
        cc.Arm.from_urdf(urdf_dir / "side_branch.urdf", "tool", locked_joints={"finger_joint1": "x"})
    with pytest.raises(cc.ModelError, match=re.escape("locked joint 'nope': does not exist in the URDF")):
        cc.Arm.from_urdf(panda_path, "panda_hand_tcp", locked_joints={"nope": 0.0})
    with pytest.raises(cc.ModelError, match=re.escape("locked joint 'panda_joint8': is fixed")):
        cc.Arm.from_urdf(panda_path, "panda_hand_tcp", locked_joints={"panda_joint8": 0.0})


# --------------------------------------------------------------------------------------------
# Model errors


# A reason each bad file must be rejected for (not just any error); files added later without
# an entry here are still checked for "<file>: <element>: <reason>".
BAD_REASONS = {
    "cycle.urdf": "cycle",
    "duplicate_link.urdf": "defined more than once",
    "floating_joint.urdf": "floating",
    "inertia_not_psd.urdf": "not positive semi-definite",
    "inertia_triangle.urdf": "triangle inequality",
    "massless_leaf.urdf": "massless",
    "mimic_joint.urdf": "mimic",
    "missing_parent_link.urdf": "does not exist",
    "negative_mass.urdf": "mass -1.2",
    "not_xml.urdf": "not well-formed XML",
    "planar_joint.urdf": "planar",
    "spherical_joint.urdf": "spherical",
    "two_roots.urdf": "several root links",
    "zero_axis.urdf": "zero",
}

BAD_FILES = sorted((Path(__file__).resolve().parents[1] / "urdfs" / "bad").glob("*.urdf"))


def test_there_are_bad_urdfs_to_check():
    assert len(BAD_FILES) >= len(BAD_REASONS)


@pytest.mark.parametrize("path", BAD_FILES, ids=[p.name for p in BAD_FILES])
def test_every_bad_urdf_raises_model_error_naming_file_and_reason(path: Path):
    with pytest.raises(cc.ModelError) as info:
        cc.Arm.from_urdf(path, "tool")
    message = str(info.value)
    assert isinstance(info.value, cc.ClosedChainError)
    assert path.name in message
    # file:line: element: reason (the line where the element has one).
    assert re.search(re.escape(path.name) + r"(:\d+)?: .+: .+", message), message
    assert "tip link 'tool'" not in message, f"rejected for the wrong reason: {message}"
    if path.name in BAD_REASONS:
        assert BAD_REASONS[path.name] in message, message
    # The same document from a string: the same reason, attributed to <string>.
    with pytest.raises(cc.ModelError, match=r"^<string>(:\d+)?: .+: .+") as info2:
        cc.Arm.from_urdf_string(path.read_text(), "tool")
    assert message.split(": ", 1)[1] == str(info2.value).split(": ", 1)[1]


def test_missing_file_tip_and_base_are_model_errors(panda_path, urdf_dir):
    with pytest.raises(cc.ModelError, match=r"no_such\.urdf: file: cannot be read"):
        cc.Arm.from_urdf(urdf_dir / "no_such.urdf", "tool")
    with pytest.raises(cc.ModelError, match=re.escape("tip link 'nope': does not exist in the URDF")):
        cc.Arm.from_urdf(panda_path, "nope")
    with pytest.raises(cc.ModelError, match=re.escape("base link 'nope': does not exist in the URDF")):
        cc.Arm.from_urdf(panda_path, "panda_hand_tcp", base_link="nope")
    with pytest.raises(cc.ModelError, match=re.escape("tip link 'right_tool': is not below base link 'left_base'")):
        cc.Arm.from_urdf(urdf_dir / "two_arm_one_file.urdf", "right_tool", base_link="left_base")
    with pytest.raises(cc.ModelError, match=re.escape("without any movable joint")):
        cc.Arm.from_urdf(panda_path, "panda_hand", base_link="panda_link7")


def test_urdf_string_round_trip(panda_path, q7):
    a = cc.Arm.from_urdf(panda_path, "panda_hand_tcp")
    b = cc.Arm.from_urdf_string(panda_path.read_text(), "panda_hand_tcp")
    np.testing.assert_array_equal(a.crba(q7), b.crba(q7))
    with pytest.raises(cc.ModelError, match=r"^<string>:1: document: is not well-formed XML"):
        cc.Arm.from_urdf_string("<robot", "tool")


# --------------------------------------------------------------------------------------------
# Threads


def test_concurrent_calls_on_one_arm_give_serial_answers(panda: cc.Arm):
    rng = np.random.default_rng(3)
    qs = [rng.uniform(-2, 2, 7) for _ in range(40)]
    expected = [panda.rnea(q, q, q) for q in qs]
    failures = []

    def work():
        for _ in range(25):
            for q, e in zip(qs, expected):
                if not np.array_equal(panda.rnea(q, q, q), e):
                    failures.append(q)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not failures
