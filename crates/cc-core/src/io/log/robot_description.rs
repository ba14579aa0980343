//! `/robot_description/arm{i}`: each arm's URDF as a `foxglove.RobotDescription`, published
//! once when the log is created, so that Foxglove's 3D panel draws the arms with no URDF layer
//! to add by hand.
//!
//! The URDF's link and joint names are prefixed `arm{i}/` (every `<link name>`, `<joint name>`,
//! `<parent link>`, `<child link>` and `<mimic joint>`), so that they are the frames of `/tf`
//! and the joint names of `/joints`. The text is otherwise copied byte for byte (materials,
//! meshes, comments, extensions).
//!
//! Which attachment is an arm's URDF: the first one that is a URDF of the arm's robot name
//! holding its base and tip links and every movable joint of it (two arms of one model share
//! one). An arm without one gets no description topic.

use crate::arm::model::ArmModel;

/// What a URDF names: the robot, its links and its joints (unprefixed).
#[derive(Debug, Default, Clone, PartialEq)]
pub(super) struct UrdfNames {
    pub robot: String,
    pub links: Vec<String>,
    pub joints: Vec<String>,
}

impl UrdfNames {
    /// True when this URDF defines `arm` (robot name, base and tip links, every joint).
    pub fn defines(&self, arm: &ArmModel) -> bool {
        let has_link = |l: &str| self.links.iter().any(|x| x == l);
        (self.robot == arm.name() || self.robot.is_empty())
            && has_link(arm.base_link())
            && has_link(arm.tip_link())
            && arm.joint_names().all(|j| self.joints.iter().any(|x| x == j))
    }
}

/// 1-based line of byte `at` in `xml`, for error messages.
fn line_of(xml: &str, at: usize) -> usize {
    1 + xml.as_bytes()[..at.min(xml.len())].iter().filter(|&&b| b == b'\n').count()
}

/// Skips to just after `end`, searching from `from`; an error naming what was left open.
fn skip_past(xml: &str, from: usize, end: &str, what: &str, start: usize) -> Result<usize, String> {
    xml[from..]
        .find(end)
        .map(|i| from + i + end.len())
        .ok_or_else(|| format!("line {}: {what} is never closed (no `{end}`)", line_of(xml, start)))
}

/// The URDF `xml` with every link and joint name prefixed by `prefix`, and the names it holds.
///
/// A small XML tokenizer (comments, CDATA, processing instructions and declarations are copied
/// as they are); errors name the line and what is malformed.
pub(super) fn prefixed_urdf(xml: &str, prefix: &str) -> Result<(String, UrdfNames), String> {
    let b = xml.as_bytes();
    let mut out = String::with_capacity(xml.len() + 64 * prefix.len());
    let mut names = UrdfNames::default();
    let mut copied = 0; // xml[..copied] is in `out`
    let mut i = 0;
    while let Some(lt) = xml[i..].find('<').map(|n| i + n) {
        let rest = &xml[lt..];
        if rest.starts_with("<!--") {
            i = skip_past(xml, lt + 4, "-->", "a comment", lt)?;
            continue;
        }
        if rest.starts_with("<![CDATA[") {
            i = skip_past(xml, lt + 9, "]]>", "a CDATA section", lt)?;
            continue;
        }
        if rest.starts_with("<?") {
            i = skip_past(xml, lt + 2, "?>", "a processing instruction", lt)?;
            continue;
        }
        if rest.starts_with("<!") || rest.starts_with("</") {
            i = skip_past(xml, lt + 2, ">", "a tag", lt)?;
            continue;
        }
        // A start tag: its name, then attributes up to `>` or `/>`.
        let mut p = lt + 1;
        while p < b.len() && !b[p].is_ascii_whitespace() && b[p] != b'>' && b[p] != b'/' {
            p += 1;
        }
        let tag = &xml[lt + 1..p];
        loop {
            while p < b.len() && b[p].is_ascii_whitespace() {
                p += 1;
            }
            match b.get(p) {
                None => return Err(format!("line {}: tag <{tag}> is never closed", line_of(xml, lt))),
                Some(b'>') => break,
                Some(b'/') => {
                    p += 1;
                    continue;
                }
                Some(_) => {}
            }
            let name_start = p;
            while p < b.len() && b[p] != b'=' && !b[p].is_ascii_whitespace() && b[p] != b'>' {
                p += 1;
            }
            let attr = &xml[name_start..p];
            while p < b.len() && b[p].is_ascii_whitespace() {
                p += 1;
            }
            if b.get(p) != Some(&b'=') {
                return Err(format!("line {}: <{tag}> attribute `{attr}` has no value", line_of(xml, name_start)));
            }
            p += 1;
            while p < b.len() && b[p].is_ascii_whitespace() {
                p += 1;
            }
            let quote = match b.get(p) {
                Some(&q @ (b'"' | b'\'')) => q,
                _ => {
                    return Err(format!("line {}: <{tag}> attribute `{attr}` is not quoted", line_of(xml, name_start)));
                }
            };
            let value_start = p + 1;
            let value_end = xml[value_start..].find(quote as char).map(|n| value_start + n).ok_or_else(|| {
                format!("line {}: <{tag}> attribute `{attr}` is never closed", line_of(xml, name_start))
            })?;
            let value = &xml[value_start..value_end];
            let renamed = match (tag, attr) {
                ("robot", "name") => {
                    names.robot = value.to_owned();
                    false
                }
                ("link", "name") => {
                    names.links.push(value.to_owned());
                    true
                }
                ("joint", "name") => {
                    names.joints.push(value.to_owned());
                    true
                }
                ("parent" | "child", "link") | ("mimic", "joint") => true,
                _ => false,
            };
            if renamed {
                out.push_str(&xml[copied..value_start]);
                out.push_str(prefix);
                copied = value_start;
            }
            p = value_end + 1;
        }
        i = p + 1;
    }
    out.push_str(&xml[copied..]);
    if names.robot.is_empty() && names.links.is_empty() {
        return Err("no <robot> with links: not a URDF".to_owned());
    }
    Ok((out, names))
}

/// Standard base64 (RFC 4648, with padding): `data` of a `foxglove.RobotDescription`.
pub(super) fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let n = chunk.iter().enumerate().fold(0u32, |n, (i, &b)| n | (u32::from(b) << (16 - 8 * i)));
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Per arm, its URDF from `attachments` with names prefixed `arm{i}/` (see the module
/// documentation), or `None` when no attachment defines it.
pub(super) fn arm_descriptions(arms: &[ArmModel], attachments: &[(String, Vec<u8>)]) -> Vec<Option<String>> {
    let parsed: Vec<(&str, UrdfNames)> = attachments
        .iter()
        .filter_map(|(_, data)| {
            let text = std::str::from_utf8(data).ok()?;
            let (_, names) = prefixed_urdf(text, "").ok()?;
            Some((text, names))
        })
        .collect();
    arms.iter()
        .enumerate()
        .map(|(i, arm)| {
            let (text, _) = parsed.iter().find(|(_, names)| names.defines(arm))?;
            prefixed_urdf(text, &super::layout::prefix(i)).ok().map(|(xml, _)| xml)
        })
        .collect()
}

/// The `foxglove.RobotDescription` message of a URDF: `{url: "", format: "urdf", data}`.
pub(super) fn message(urdf: &str) -> Vec<u8> {
    let v = serde_json::json!({ "url": "", "format": "urdf", "data": base64(urdf.as_bytes()) });
    v.to_string().into_bytes()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_of_links_and_joints_are_prefixed_and_nothing_else_changes() {
        let xml = r#"<?xml version="1.0"?>
<!-- <link name="in_a_comment"/> -->
<robot name='r'>
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base"><visual><geometry><box size="1 1 1"/></geometry><material name="grey"/></visual></link>
  <link name = 'l1'/>
  <joint name="j1" type="revolute"><parent link="base"/><child  link="l1"/><mimic joint="j0"/></joint>
  <gazebo reference="l1"/>
</robot>"#;
        let (out, names) = prefixed_urdf(xml, "arm2/").unwrap();
        let expected = xml
            .replace(r#"<link name="base">"#, r#"<link name="arm2/base">"#)
            .replace("<link name = 'l1'/>", "<link name = 'arm2/l1'/>")
            .replace(r#"<joint name="j1""#, r#"<joint name="arm2/j1""#)
            .replace(r#"<parent link="base"/>"#, r#"<parent link="arm2/base"/>"#)
            .replace(r#"<child  link="l1"/>"#, r#"<child  link="arm2/l1"/>"#)
            .replace(r#"<mimic joint="j0"/>"#, r#"<mimic joint="arm2/j0"/>"#);
        assert_eq!(out, expected);
        assert_eq!(names.robot, "r");
        assert_eq!(names.links, ["base", "l1"]);
        assert_eq!(names.joints, ["j1"]);
    }

    #[test]
    fn malformed_xml_is_an_error_naming_the_line() {
        let e = prefixed_urdf("<robot name=\"r\">\n<link name=\"a/>\n", "p/").unwrap_err();
        assert!(e.contains("line 2") && e.contains("never closed"), "{e}");
        let e = prefixed_urdf("<robot>\n<!-- open", "p/").unwrap_err();
        assert!(e.contains("line 2") && e.contains("comment"), "{e}");
        let e = prefixed_urdf("<robot name=r>", "p/").unwrap_err();
        assert!(e.contains("line 1") && e.contains("not quoted"), "{e}");
        assert!(prefixed_urdf("hello", "p/").unwrap_err().contains("not a URDF"));
    }

    #[test]
    fn base64_matches_rfc_4648_test_vectors() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded, "{plain:?}");
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }
}
