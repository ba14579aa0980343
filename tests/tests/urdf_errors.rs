//! Every malformed or unsupported URDF is rejected with a message that names the file, the
//! element and the reason — never a panic (DESIGN §9).

use cc_core::{ArmModel, UrdfOptions};
use cc_tests::repo_root;

fn error_for(file: &str, options: &UrdfOptions) -> String {
    let path = repo_root().join("tests/urdfs/bad").join(file);
    match ArmModel::from_urdf_file(&path, "tool", options) {
        Ok(_) => panic!("{file} was accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_rejected(file: &str, needles: &[&str]) {
    let msg = error_for(file, &UrdfOptions::default());
    assert!(msg.contains(file), "{file}: message does not name the file: {msg}");
    for n in needles {
        assert!(msg.contains(n), "{file}: message lacks '{n}': {msg}");
    }
}

#[test]
fn malformed_xml_is_rejected() {
    assert_rejected("not_xml.urdf", &["document", "not well-formed XML"]);
}

#[test]
fn unreadable_file_is_rejected() {
    let err = ArmModel::from_urdf_file("/nonexistent/arm.urdf", "tool", &UrdfOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("/nonexistent/arm.urdf") && msg.contains("cannot be read"), "{msg}");
}

#[test]
fn tree_defects_are_rejected() {
    assert_rejected("missing_parent_link.urdf", &["joint '", "does not exist"]);
    assert_rejected("duplicate_link.urdf", &["link '", "defined more than once"]);
    assert_rejected("cycle.urdf", &["cycle"]);
    assert_rejected("two_roots.urdf", &["several root links"]);
}

#[test]
fn unsupported_joints_on_the_path_are_rejected() {
    assert_rejected("floating_joint.urdf", &["is floating", "path from base to tip"]);
    assert_rejected("planar_joint.urdf", &["is planar", "path from base to tip"]);
    assert_rejected("spherical_joint.urdf", &["is spherical", "path from base to tip"]);
    assert_rejected("mimic_joint.urdf", &["mimic joint"]);
    assert_rejected("zero_axis.urdf", &["<axis>", "zero"]);
}

#[test]
fn non_physical_inertias_are_rejected() {
    assert_rejected("negative_mass.urdf", &["<inertial>", "mass -"]);
    assert_rejected("inertia_not_psd.urdf", &["<inertial>", "not positive semi-definite"]);
    assert_rejected("inertia_triangle.urdf", &["<inertial>", "triangle inequality"]);
    assert_rejected("massless_leaf.urdf", &["massless movable leaf"]);
}

#[test]
fn path_errors_name_the_links() {
    let path = repo_root().join("models/ur5.urdf");
    let msg = ArmModel::from_urdf_file(&path, "no_such_link", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(msg.contains("tip link 'no_such_link'") && msg.contains("does not exist"), "{msg}");
    let opts = UrdfOptions { base_link: Some("wrist_2_link".into()), ..Default::default() };
    let msg = ArmModel::from_urdf_file(&path, "shoulder_link", &opts).unwrap_err().to_string();
    assert!(msg.contains("is not below base link 'wrist_2_link'"), "{msg}");
    let opts = UrdfOptions { locked_joints: vec![("nope".into(), 0.0)], ..Default::default() };
    let msg = ArmModel::from_urdf_file(&path, "tool0", &opts).unwrap_err().to_string();
    assert!(msg.contains("locked joint 'nope'"), "{msg}");
}

#[test]
fn garbage_never_panics() {
    // Truncations of a valid file at every 97th byte: each must give an error or a model.
    let xml = std::fs::read_to_string(repo_root().join("models/panda.urdf")).unwrap();
    for cut in (0..xml.len()).step_by(97) {
        if !xml.is_char_boundary(cut) {
            continue;
        }
        let _ = ArmModel::from_urdf_str(&xml[..cut], "panda_hand_tcp", &UrdfOptions::default());
    }
}
