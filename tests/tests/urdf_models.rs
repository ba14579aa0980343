//! Reading arms from URDF: the shipped models, limits, locking joints on and off the path.

use cc_core::arm::{kinematics, rnea};
use cc_core::{ArmData, ArmModel, JointKind, UrdfOptions};
use cc_tests::{PANDA_TIP, Rng, assert_close, repo_root, shipped};

#[test]
fn shipped_arms_have_their_published_structure() {
    let ur5 = shipped("ur5");
    assert_eq!(ur5.dof(), 6);
    assert_eq!(ur5.tip_link(), "tool0");
    assert!((ur5.total_mass() - 16.9939).abs() < 1e-9, "UR5 link masses sum to {}", ur5.total_mass());
    let efforts: Vec<f64> = ur5.joints().iter().map(|j| j.limits.effort).collect();
    assert_eq!(efforts, vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0]);
    let panda = shipped("panda");
    assert_eq!(panda.dof(), 7);
    assert_eq!(panda.joint_names().collect::<Vec<_>>(), (1..=7).map(|i| format!("panda_joint{i}")).collect::<Vec<_>>());
    assert!(panda.joints().iter().all(|j| j.kind == JointKind::Revolute && j.limits.lower < j.limits.upper));
    assert_eq!(panda.joints()[0].limits.effort, 87.0);
    assert_eq!(panda.joints()[6].limits.effort, 12.0);
}

#[test]
fn locking_a_path_joint_removes_it_and_keeps_the_kinematics() {
    let path = repo_root().join("models/panda.urdf");
    let opts = UrdfOptions { locked_joints: vec![("panda_joint3".into(), 0.4)], ..Default::default() };
    let six = ArmModel::from_urdf_file(&path, PANDA_TIP, &opts).unwrap();
    let seven = shipped("panda");
    assert_eq!(six.dof(), 6);
    let mut rng = Rng::new(5);
    let q6 = rng.vector(6, -1.5, 1.5);
    let mut q7 = q6.clone();
    q7.insert(2, 0.4);
    let (mut d6, mut d7) = (ArmData::new(&six), ArmData::new(&seven));
    let x6 = kinematics::tool_pose(&six, &mut d6, &q6).unwrap();
    let x7 = kinematics::tool_pose(&seven, &mut d7, &q7).unwrap();
    assert_close("tool pose", x6.to_homogeneous().as_slice(), x7.to_homogeneous().as_slice(), 1e-14);
    let g6 = rnea::gravity_torques(&six, &mut d6, &q6).unwrap().clone();
    let g7 = rnea::gravity_torques(&seven, &mut d7, &q7).unwrap().clone();
    let g7_without_3: Vec<f64> = g7.iter().enumerate().filter(|(i, _)| *i != 2).map(|(_, v)| *v).collect();
    assert_close("gravity torques", g6.as_slice(), &g7_without_3, 1e-12);
}

#[test]
fn off_path_branches_are_locked_and_merged() {
    let path = repo_root().join("tests/urdfs/side_branch.urdf");
    let open = ArmModel::from_urdf_file(&path, "tool", &UrdfOptions::default()).unwrap();
    let bent = UrdfOptions {
        locked_joints: vec![("finger_joint1".into(), 1.0), ("finger_joint2".into(), -0.5)],
        ..Default::default()
    };
    let closed = ArmModel::from_urdf_file(&path, "tool", &bent).unwrap();
    assert_eq!(open.dof(), closed.dof());
    assert!(!open.joint_names().any(|n| n.starts_with("finger")));
    assert!((open.total_mass() - closed.total_mass()).abs() < 1e-12, "locking moves mass, it does not remove it");
    // The finger's mass sits elsewhere, so the gravity torques differ.
    let q = vec![0.3; open.dof()];
    let (mut a, mut b) = (ArmData::new(&open), ArmData::new(&closed));
    let ga = rnea::gravity_torques(&open, &mut a, &q).unwrap().clone();
    let gb = rnea::gravity_torques(&closed, &mut b, &q).unwrap().clone();
    assert!((ga - gb).amax() > 1e-6);
    // Every link, the locked ones included, has a frame.
    for name in ["finger1", "finger2", "camera", "tool"] {
        assert!(open.frames().iter().any(|f| f.name == name), "no frame for {name}");
    }
}

#[test]
fn one_arm_of_a_two_arm_file() {
    let path = repo_root().join("tests/urdfs/two_arm_one_file.urdf");
    let left = ArmModel::from_urdf_file(&path, "left_tool", &UrdfOptions::default()).unwrap();
    let right = ArmModel::from_urdf_file(&path, "right_tool", &UrdfOptions::default()).unwrap();
    assert!(left.joint_names().all(|n| n.starts_with("left")));
    assert!(right.joint_names().all(|n| n.starts_with("right")));
    assert_eq!(left.base_link(), "world");
}
