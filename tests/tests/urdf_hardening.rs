//! Hostile and real-world URDFs (issue 13): nothing crashes, hangs or reads forever; every error
//! names the element, the line and the attribute; numbers that would overflow the dynamics are
//! refused at load time; inertias are checked only on moving bodies, under a policy; results
//! that overflow are errors, not inf.

use std::time::Instant;

use cc_core::arm::rnea;
use cc_core::{ArmData, ArmModel, InertiaPolicy, InputError, UrdfOptions};
use cc_tests::repo_root;

/// A two-joint arm `base → j1 → l1 → j2 → l2 → tool_joint (fixed) → tool`, with `{L1_INERTIA}`
/// (l1's `<inertia>` attributes), `{J2_LIMIT}` (j2's `<limit>` element), `{BASE_EXTRA}` (elements
/// inside the base link) and `{EXTRA}` (elements at the end of `<robot>`) to fill in.
const TEMPLATE: &str = r#"<?xml version="1.0"?>
<robot name="probe">
  <link name="base">
    {BASE_EXTRA}
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="40" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.5"/>
      <inertia {L1_INERTIA}/>
    </inertial>
    <visual>
      <geometry><box size="0.1 0.1 0.2"/></geometry>
    </visual>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/>
    {J2_LIMIT}
  </joint>
  <link name="l2">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/>
    <child link="tool"/>
    <origin xyz="0 0 0.2"/>
  </joint>
  <link name="tool"/>
  {EXTRA}
</robot>
"#;

const GOOD_INERTIA: &str = r#"ixx="0.012" ixy="0" ixz="0" iyy="0.011" iyz="0" izz="0.006""#;
const GOOD_LIMIT: &str = r#"<limit lower="-2" upper="2" effort="40" velocity="2"/>"#;

fn urdf(l1_inertia: &str, j2_limit: &str, base_extra: &str, extra: &str) -> String {
    TEMPLATE
        .replace("{L1_INERTIA}", l1_inertia)
        .replace("{J2_LIMIT}", j2_limit)
        .replace("{BASE_EXTRA}", base_extra)
        .replace("{EXTRA}", extra)
}

fn good() -> String {
    urdf(GOOD_INERTIA, GOOD_LIMIT, "", "")
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).unwrap_or_else(|| panic!("'{needle}' not in the text"));
    text[..at].matches('\n').count() + 1
}

fn load(xml: &str, policy: InertiaPolicy) -> Result<ArmModel, String> {
    let opts = UrdfOptions { inertia: policy, ..UrdfOptions::default() };
    ArmModel::from_urdf_str(xml, "tool", &opts).map_err(|e| e.to_string())
}

fn error(xml: &str) -> String {
    match load(xml, InertiaPolicy::Refuse) {
        Ok(_) => panic!("accepted:\n{xml}"),
        Err(e) => e,
    }
}

#[test]
fn the_template_loads() {
    let m = load(&good(), InertiaPolicy::Refuse).unwrap();
    assert_eq!(m.dof(), 2);
    assert!(m.warnings().is_empty());
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let deep = format!("{}{}", "<x>".repeat(20_000), "</x>".repeat(20_000));
    let xml = urdf(GOOD_INERTIA, GOOD_LIMIT, "", &deep);
    let msg = error(&xml);
    assert!(msg.contains("nests elements more than 256 deep"), "{msg}");
    assert!(msg.starts_with(&format!("<string>:{}: document", line_of(&xml, "<x>"))), "{msg}");
    // Nesting a real file could have (a gazebo block 40 deep) is read past.
    let nested = format!("<gazebo>{}{}</gazebo>", "<p>".repeat(40), "</p>".repeat(40));
    assert_eq!(load(&urdf(GOOD_INERTIA, GOOD_LIMIT, "", &nested), InertiaPolicy::Refuse).unwrap().dof(), 2);
}

#[test]
fn devices_fifos_directories_and_huge_files_are_refused_without_reading() {
    let opts = UrdfOptions::default();
    let start = Instant::now();
    let msg = ArmModel::from_urdf_file("/dev/zero", "tool", &opts).unwrap_err().to_string();
    assert!(msg.starts_with("/dev/zero: file: cannot be read: it is not a regular file"), "{msg}");
    let dir = std::env::temp_dir().join(format!("cc_urdf_hardening_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let msg = ArmModel::from_urdf_file(&dir, "tool", &opts).unwrap_err().to_string();
    assert!(msg.contains("it is a directory"), "{msg}");
    // A FIFO with no writer: opening it would block forever.
    let fifo = dir.join("arm.urdf");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    if made {
        let msg = ArmModel::from_urdf_file(&fifo, "tool", &opts).unwrap_err().to_string();
        assert!(msg.contains("not a regular file"), "{msg}");
        std::fs::remove_file(&fifo).unwrap();
    }
    // A sparse file past the cap: refused by its size, not read.
    let big = dir.join("big.urdf");
    std::fs::File::create(&big).unwrap().set_len(cc_core::arm::urdf_document::MAX_FILE_BYTES + 1).unwrap();
    let msg = ArmModel::from_urdf_file(&big, "tool", &opts).unwrap_err().to_string();
    assert!(msg.contains("a URDF may have at most 67108864"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(start.elapsed().as_secs_f64() < 5.0, "took {:?}", start.elapsed());
}

#[test]
fn a_chain_of_20000_fixed_joints_loads() {
    let n = 20_000;
    let mut xml = String::from("<robot name=\"chain\">\n");
    for i in 0..n + 2 {
        xml += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"0.01\"/><inertia ixx=\"1e-5\" ixy=\"0\" ixz=\"0\" iyy=\"1e-5\" iyz=\"0\" izz=\"1e-5\"/></inertial></link>\n"
        );
    }
    xml +=
        "<joint name=\"j0\" type=\"revolute\"><parent link=\"l0\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/></joint>\n";
    for i in 1..=n {
        xml += &format!(
            "<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{i}\"/><child link=\"l{}\"/><origin xyz=\"0 0 0.001\"/></joint>\n",
            i + 1
        );
    }
    xml += "</robot>\n";
    let m = ArmModel::from_urdf_str(&xml, &format!("l{}", n + 1), &UrdfOptions::default()).unwrap();
    assert_eq!(m.dof(), 1);
    assert_eq!(m.frames().len(), n + 2);
    assert!((m.total_mass() - 0.01 * (n + 1) as f64).abs() < 1e-9);
    // The tip sits 20 m up the chain.
    assert!((m.tool().placement.translation.z - 0.001 * n as f64).abs() < 1e-9);
}

#[test]
fn errors_name_the_element_the_line_and_the_attribute() {
    let j2_line = |xml: &str| line_of(xml, "<limit lower=\"-2\" upper=\"2\" effort=\"40\"/>");
    let xml = urdf(GOOD_INERTIA, r#"<limit lower="-2" upper="2" effort="40"/>"#, "", "");
    assert_eq!(error(&xml), format!("<string>:{}: joint 'j2' <limit>: attribute 'velocity' is missing", j2_line(&xml)));

    let xml = urdf(r#"ixx="0.012" ixy="0" ixz="0" iyy="abc" iyz="0" izz="0.006""#, GOOD_LIMIT, "", "");
    let msg = error(&xml);
    assert_eq!(
        msg,
        format!(
            "<string>:{}: link 'l1' <inertial> <inertia>: attribute 'iyy' is 'abc', not a number",
            line_of(&xml, "iyy=\"abc\"")
        )
    );

    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "<origin xyz=\"0 0 0.2\"/>\n    <axis xyz=\"0 1 0\"/>",
            "<origin xyz=\"0 0.2\"/>\n    <axis xyz=\"0 1 0\"/>",
            &["joint 'j2' <origin>", "attribute 'xyz' is '0 0.2': it needs 3 numbers, it has 2"],
        ),
        (
            "<axis xyz=\"0 1 0\"/>",
            "<axis xyz=\"0 one 0\"/>",
            &["joint 'j2' <axis>", "attribute 'xyz' is '0 one 0': 'one' is not a number"],
        ),
        (
            "name=\"j2\" type=\"revolute\"",
            "name=\"j2\" type=\"hinge\"",
            &["joint 'j2':", "attribute 'type' is 'hinge'"],
        ),
        ("<parent link=\"l1\"/>", "", &["joint 'j2':", "has no <parent link=…>"]),
        ("<link name=\"l2\">", "<link nam=\"l2\">", &["link:", "attribute 'name' is missing"]),
        ("<mass value=\"1.0\"/>", "", &["link 'l2' <inertial>:", "has no <mass>"]),
    ];
    for (from, to, needles) in cases {
        let base = good();
        let line = line_of(&base, from);
        let xml = base.replacen(from, to, 1);
        let msg = error(&xml);
        let (head, _) = msg.split_once(": ").unwrap();
        // The line of the element at fault: the edited one, or the element that contains it.
        let got: usize = head.trim_start_matches("<string>:").parse().unwrap_or_else(|_| panic!("no line: {msg}"));
        assert!(got <= line && got + 12 >= line, "line {got}, edit at {line}: {msg}");
        for n in needles {
            assert!(msg.contains(n), "'{n}' missing in: {msg}");
        }
        assert!(!msg.contains("XmlEvent") && !msg.contains("custom:"), "{msg}");
    }

    // Malformed XML: the line of the fault.
    let xml = good().replacen("</joint>", "</jiont>", 1);
    let msg = error(&xml);
    assert!(
        msg.starts_with(&format!("<string>:{}: document: is not well-formed XML", line_of(&xml, "</jiont>"))),
        "{msg}"
    );
    // Cut short.
    let msg = error(&good()[..good().len() / 2]);
    assert!(msg.contains("ends before its elements are closed"), "{msg}");
}

#[test]
fn what_real_files_contain_is_accepted() {
    // An empty <geometry/>, a <texture/> without a filename, a material, gazebo and transmission
    // blocks: none of it is read, none of it is refused.
    let extra = r#"<material name="m"><texture/><color rgba="1 0 0 1"/></material>
  <gazebo reference="l1"><material>Gazebo/Red</material></gazebo>
  <transmission name="t"><type>x</type><joint name="j1"/></transmission>"#;
    let base_extra = r#"<visual><geometry/><material name="m"><texture/></material></visual>"#;
    assert_eq!(load(&urdf(GOOD_INERTIA, GOOD_LIMIT, base_extra, extra), InertiaPolicy::Refuse).unwrap().dof(), 2);
}

#[test]
fn numbers_that_would_overflow_the_dynamics_are_refused_with_the_element() {
    let cases = [
        (
            "<mass value=\"1.5\"/>",
            "<mass value=\"1e308\"/>",
            "link 'l1' <inertial> <mass>: attribute 'value' gives mass 1e308 kg",
        ),
        (
            "<origin xyz=\"0 0 0.2\"/>\n    <axis",
            "<origin xyz=\"0 0 1e200\"/>\n    <axis",
            "joint 'j2' <origin>: attribute 'xyz' is 1e200 m",
        ),
        ("iyy=\"0.011\"", "iyy=\"1e300\"", "link 'l1' <inertial> <inertia>: attribute 'iyy' is 1e300 kg·m²"),
        ("<mass value=\"1.5\"/>", "<mass value=\"nan\"/>", "attribute 'value' is NaN; it must be finite"),
        ("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1e200 0\"/>", "joint 'j2' <axis>: attribute 'xyz' is 1e200"),
    ];
    for (from, to, needle) in cases {
        let base = good();
        let xml = base.replacen(from, to, 1);
        assert_ne!(xml, base, "{from}");
        let msg = error(&xml);
        assert!(msg.contains(needle), "'{needle}' missing in: {msg}");
        assert!(msg.starts_with(&format!("<string>:{}:", line_of(&xml, to.lines().next().unwrap_or(to)))), "{msg}");
    }
}

#[test]
fn results_that_overflow_are_errors_naming_the_quantity() {
    let path = repo_root().join("models/panda.urdf");
    let m = ArmModel::from_urdf_file(&path, "panda_hand_tcp", &UrdfOptions::default()).unwrap();
    let mut d = ArmData::new(&m);
    let n = m.dof();
    let (q, qdd) = (vec![0.3; n], vec![0.0; n]);
    let e = rnea::rnea(&m, &mut d, &q, &vec![1e200; n], &qdd).unwrap_err();
    assert_eq!(e, InputError::NonFiniteResult { what: "rnea: tau" });
    assert!(e.to_string().starts_with("rnea: tau is not finite although every input was"), "{e}");
    assert!(rnea::nle(&m, &mut d, &q, &vec![1e200; n]).is_err());
    // An axis whose norm overflows is refused when the model is built from parts, too.
    let mut parts = m.to_parts();
    parts.joints[0].axis = nalgebra::Vector3::new(0.0, 1e200, 0.0);
    let msg = ArmModel::from_parts(parts).unwrap_err().to_string();
    assert!(msg.contains("joint 'panda_joint1': axis is zero or not finite"), "{msg}");
    // A large but representable velocity still gives an answer.
    assert!(rnea::rnea(&m, &mut d, &q, &vec![1e3; n], &qdd).is_ok());
}

/// l1's inertia with principal moments (0.001, 0.001, 0.01): 0.001 + 0.001 < 0.01.
const TRIANGLE: &str = r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01""#;

#[test]
fn a_moving_body_with_a_non_physical_inertia_follows_the_policy() {
    let xml = urdf(TRIANGLE, GOOD_LIMIT, "", "");
    let msg = error(&xml);
    assert!(
        msg.starts_with(&format!(
            "<string>:{}: link 'l1' <inertial>: inertia violates the triangle inequality",
            line_of(&xml, "<inertial>\n      <origin xyz=\"0 0 0.1\"/>\n      <mass value=\"1.5\"")
        )),
        "{msg}"
    );
    assert!(
        msg.contains("1.000000e-3") && msg.contains("1.000000e-2") && msg.contains("'warn'") && msg.contains("'fix'"),
        "{msg}"
    );

    let warned = load(&xml, InertiaPolicy::Warn).unwrap();
    assert_eq!(warned.warnings().len(), 1, "{:?}", warned.warnings());
    assert!(
        warned.warnings()[0].contains("link 'l1' <inertial>") && warned.warnings()[0].contains("accepted as it is")
    );
    assert_eq!(warned.bodies()[0].inertia_com[(2, 2)], 0.01);
    // The copies keep the policy (and do not refuse what was accepted).
    assert_eq!(warned.with_gravity(nalgebra::Vector3::new(0.0, 0.0, -1.0)).unwrap().warnings().len(), 1);

    let fixed = load(&xml, InertiaPolicy::Fix).unwrap();
    assert_eq!(fixed.warnings().len(), 1);
    assert!(fixed.warnings()[0].contains("replaced by the nearest physical inertia"), "{:?}", fixed.warnings());
    let i = fixed.bodies()[0].inertia_com;
    assert!(cc_core::arm::model::validate_inertia(1.5, &i).is_ok(), "{i}");
    // (1, 1, 10)·1e-3 projected onto λ₁ + λ₂ = λ₃: (11, 11, 22)·1e-3 / 3.
    assert!((i[(0, 0)] - 0.011 / 3.0).abs() < 1e-12 && (i[(2, 2)] - 0.022 / 3.0).abs() < 1e-12, "{i}");
    assert!(load(&good(), InertiaPolicy::Fix).unwrap().warnings().is_empty());
}

#[test]
fn links_that_never_move_are_not_checked() {
    // A base with a non-PSD inertia, and a sensor welded to it violating the triangle
    // inequality (as anymal's, b1's, pr2's sensor mounts do): neither moves.
    let base_extra =
        r#"<inertial><mass value="5"/><inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;
    let extra = r#"<link name="sensor"><inertial><mass value="0.1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/></inertial></link>
  <joint name="sensor_joint" type="fixed"><parent link="base"/><child link="sensor"/></joint>"#;
    let m = load(&urdf(GOOD_INERTIA, GOOD_LIMIT, base_extra, extra), InertiaPolicy::Refuse).unwrap();
    assert!(m.warnings().is_empty());
    // The same sensor welded to a moving link is checked.
    let moving =
        extra.replace("<parent link=\"base\"/>", "<parent link=\"l2\"/>").replace("izz=\"0.01\"", "izz=\"0.1\"");
    let msg = error(&urdf(GOOD_INERTIA, GOOD_LIMIT, "", &moving));
    assert!(msg.contains("body moved by joint 'j2' (links l2 + sensor merged)") && msg.contains("triangle"), "{msg}");
}

#[test]
fn a_mimic_joint_on_the_path_is_an_unsupported_feature_off_it_is_locked() {
    let mimic = r#"<limit lower="-2" upper="2" effort="40" velocity="2"/><mimic joint="j1" multiplier="1"/>"#;
    let msg = error(&urdf(GOOD_INERTIA, mimic, "", ""));
    assert!(msg.contains("joint 'j2': is a mimic joint (of 'j1') on the path from base to tip: mimic joints are an unsupported feature"), "{msg}");
    // A mimicking finger off the path is locked like any other off-path joint.
    let finger = r#"<link name="finger"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="finger_joint" type="prismatic"><parent link="l2"/><child link="finger"/><limit effort="1" velocity="1" upper="0.04"/><mimic joint="j2"/></joint>"#;
    assert_eq!(load(&urdf(GOOD_INERTIA, GOOD_LIMIT, "", finger), InertiaPolicy::Refuse).unwrap().dof(), 2);
}

#[test]
fn a_scenario_arm_takes_the_inertia_policy_as_a_key() {
    use cc_core::io::scenario::{DEFAULT_SCENARIO, EMBEDDED_URDFS, Scenario};
    // The UR5 with its shoulder's izz made 0.1: 0.015 + 0.015 < 0.1.
    let good =
        r#"<inertia ixx="0.014972358333333331" ixy="0" ixz="0" iyy="0.014972358333333331" iyz="0" izz="0.01040625"/>"#;
    let bad = good.replace("izz=\"0.01040625\"", "izz=\"0.1\"");
    let load = |text: &str| {
        Scenario::from_str_with(text, "s.toml", &|p: &str| {
            let name = std::path::Path::new(p).file_name().and_then(|f| f.to_str()).unwrap_or(p);
            let (n, t) = EMBEDDED_URDFS.iter().find(|(n, _)| *n == name).ok_or("no such file")?;
            let t = if *n == "ur5.urdf" { t.replacen(good, &bad, 1) } else { t.to_string() };
            assert!(*n != "ur5.urdf" || t.contains(&bad), "the UR5 was not edited");
            Ok((n.to_string(), t))
        })
    };
    let msg = load(DEFAULT_SCENARIO).unwrap_err().to_string();
    assert!(
        msg.starts_with("s.toml: arms[0]: ur5.urdf:")
            && msg.contains("link 'shoulder_link' <inertial>: inertia violates the triangle inequality"),
        "{msg}"
    );
    let with = |policy: &str| {
        DEFAULT_SCENARIO.replacen("tip = \"tool0\"", &format!("tip = \"tool0\"\ninertia = \"{policy}\""), 1)
    };
    let fixed = load(&with("fix")).unwrap();
    let arm = &fixed.truth.arms()[0];
    assert_eq!(arm.warnings().len(), 1);
    assert!(arm.warnings()[0].starts_with("ur5.urdf:") && arm.warnings()[0].contains("'fix'"), "{:?}", arm.warnings());
    let msg = load(&with("balance")).unwrap_err().to_string();
    assert!(msg.contains("arms[0].inertia: 'balance' is not an inertia policy"), "{msg}");
}
