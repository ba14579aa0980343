//! The URDF document: the elements closedchain reads, each with the line it is on.
//!
//! A streaming reader over quick-xml's event pull parser, not a recursive deserializer: nesting
//! costs heap (one name per open element, bounded by [`MAX_DEPTH`]), never stack, so a
//! 20,000-deep `<x>` is an error, not a stack overflow (which no `catch_unwind` can catch).
//! Every value is checked where it is read, so every error names the element (`joint 'elbow'
//! <limit>`), the line and the attribute.
//!
//! Read: `<robot name>`; `<link name>` with `<inertial>` (`<origin xyz rpy>`, `<mass value>`,
//! `<inertia ixx … izz>`); `<joint name type>` with `<origin>`, `<parent link>`, `<child link>`,
//! `<axis xyz>`, `<limit lower upper effort velocity>` and `<mimic>`. As in urdfdom, the first of
//! repeated child elements counts. Everything else (visuals, collisions, materials, textures,
//! transmissions, gazebo blocks) is skipped unread: the viewer reads the URDF text itself.
//!
//! Every number must be finite, and masses, offsets and inertias lie within the bounds of
//! [`crate::arm::physical`].

use std::path::Path;

use quick_xml::events::{BytesStart, Event};

use crate::arm::physical::{MAX_INERTIA, MAX_LENGTH, MAX_MASS};
use crate::error::ModelError;

/// Deepest element nesting accepted. Real URDFs nest about 6 deep (robot, link, visual,
/// geometry, mesh); gazebo plugin blocks a few more.
pub const MAX_DEPTH: usize = 256;

/// Largest URDF file read, bytes (the biggest real robot files are a few MB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// `<origin xyz rpy>`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Origin {
    /// Translation, m.
    pub xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw, rad.
    pub rpy: [f64; 3],
}

/// `<inertial>` of a link.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inertial {
    /// Line of `<inertial>`.
    pub line: usize,
    /// Pose of the centre-of-mass frame in the link frame.
    pub origin: Origin,
    /// `<mass value>`, kg.
    pub mass: f64,
    /// `<inertia>`: `[ixx, ixy, ixz, iyy, iyz, izz]` about the CoM, in the CoM frame.
    pub inertia: [f64; 6],
}

/// `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// `name`.
    pub name: String,
    /// Line of `<link>`.
    pub line: usize,
    /// `None` when the link has no `<inertial>` (massless).
    pub inertial: Option<Inertial>,
}

/// A joint's `type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// `revolute`.
    Revolute,
    /// `continuous`.
    Continuous,
    /// `prismatic`.
    Prismatic,
    /// `fixed`.
    Fixed,
    /// `floating`.
    Floating,
    /// `planar`.
    Planar,
    /// `spherical`.
    Spherical,
}

impl JointType {
    /// The URDF name.
    pub fn name(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Floating => "floating",
            JointType::Planar => "planar",
            JointType::Spherical => "spherical",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            "floating" => JointType::Floating,
            "planar" => JointType::Planar,
            "spherical" => JointType::Spherical,
            _ => return None,
        })
    }
}

/// `<limit>` of a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Line of `<limit>`.
    pub line: usize,
    /// `lower` (default 0).
    pub lower: f64,
    /// `upper` (default 0).
    pub upper: f64,
    /// `effort` (required, as in urdfdom).
    pub effort: f64,
    /// `velocity` (required).
    pub velocity: f64,
}

/// `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// `name`.
    pub name: String,
    /// Line of `<joint>`.
    pub line: usize,
    /// `type`.
    pub kind: JointType,
    /// `<origin>`: the joint frame in the parent link's frame.
    pub origin: Origin,
    /// `<parent link>`.
    pub parent: String,
    /// `<child link>`.
    pub child: String,
    /// `<axis xyz>` (default `1 0 0`), as written (not normalised).
    pub axis: [f64; 3],
    /// Line of `<axis>` (the joint's line when there is none).
    pub axis_line: usize,
    /// `<limit>`, when present.
    pub limit: Option<Limit>,
    /// The joint named by `<mimic joint>`, when present.
    pub mimic: Option<String>,
}

/// A URDF document: its links and joints in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Document {
    /// `<robot name>`, empty when absent.
    pub name: String,
    /// Every `<link>` that is a child of `<robot>`.
    pub links: Vec<Link>,
    /// Every `<joint>` that is a child of `<robot>`.
    pub joints: Vec<Joint>,
}

/// Reads a URDF file as text: a regular file of at most [`MAX_FILE_BYTES`], UTF-8 (see
/// [`crate::text_file::read_bounded`]). Errors name `path`.
pub fn read_text(path: &Path) -> Result<String, ModelError> {
    crate::text_file::read_bounded(path, "a URDF", MAX_FILE_BYTES)
}

/// Line numbers of byte offsets, for offsets asked in increasing order (linear overall).
struct Lines<'a> {
    text: &'a [u8],
    offset: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, offset: usize) -> usize {
        let offset = offset.min(self.text.len());
        if offset < self.offset {
            self.offset = 0;
            self.line = 1;
        }
        self.line += self.text[self.offset..offset].iter().filter(|&&b| b == b'\n').count();
        self.offset = offset;
        self.line
    }
}

/// The element being read, with what is known about it so far.
enum Open {
    Robot,
    Link(Link),
    Joint(Box<PartialJoint>),
    Inertial(Box<PartialInertial>),
    /// Anything else: skipped with everything inside it.
    Other,
}

struct PartialJoint {
    name: String,
    line: usize,
    kind: JointType,
    origin: Option<Origin>,
    parent: Option<String>,
    child: Option<String>,
    axis: Option<([f64; 3], usize)>,
    limit: Option<Limit>,
    mimic: Option<String>,
}

struct PartialInertial {
    link: String,
    line: usize,
    origin: Option<Origin>,
    mass: Option<f64>,
    inertia: Option<[f64; 6]>,
}

/// An element's attributes, looked up by name, with messages naming `elem` and the attribute.
struct Attrs<'a> {
    elem: &'a str,
    line: usize,
    pairs: Vec<(String, String)>,
}

impl<'a> Attrs<'a> {
    fn of(e: &BytesStart<'_>, elem: &'a str, line: usize) -> Result<Self, ModelError> {
        let mut pairs = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|x| ModelError::new(elem, format!("has a malformed attribute ({x})")).at_line(line))?;
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|x| ModelError::new(elem, format!("attribute '{key}' cannot be decoded ({x})")).at_line(line))?
                .into_owned();
            pairs.push((key, value));
        }
        Ok(Self { elem, line, pairs })
    }

    fn fail(&self, reason: String) -> ModelError {
        ModelError::new(self.elem, reason).at_line(self.line)
    }

    fn get(&self, key: &str) -> Option<&str> {
        self.pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    fn required(&self, key: &str) -> Result<&str, ModelError> {
        self.get(key).ok_or_else(|| self.fail(format!("attribute '{key}' is missing")))
    }

    /// A finite number with `|x| ≤ bound` (`None`: any finite number; `Some(0.0)` unused).
    fn number(&self, key: &str, text: &str, bound: Option<(f64, &str)>) -> Result<f64, ModelError> {
        let x: f64 =
            text.trim().parse().map_err(|_| self.fail(format!("attribute '{key}' is '{text}', not a number")))?;
        if !x.is_finite() {
            return Err(self.fail(format!("attribute '{key}' is {x}; it must be finite")));
        }
        if let Some((max, unit)) = bound
            && x.abs() > max
        {
            return Err(self.fail(format!("attribute '{key}' is {x:e} {unit}; its magnitude may be at most {max:e}")));
        }
        Ok(x)
    }

    fn optional_number(&self, key: &str, default: f64) -> Result<f64, ModelError> {
        match self.get(key) {
            Some(t) => self.number(key, t, None),
            None => Ok(default),
        }
    }

    /// Three numbers separated by whitespace (`xyz`, `rpy`).
    fn vec3(&self, key: &str, bound: Option<(f64, &str)>) -> Result<Option<[f64; 3]>, ModelError> {
        let Some(text) = self.get(key) else { return Ok(None) };
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.fail(format!("attribute '{key}' is '{text}': it needs 3 numbers, it has {}", parts.len())));
        }
        let mut out = [0.0; 3];
        for (o, p) in out.iter_mut().zip(&parts) {
            *o = self.number(key, p, bound).map_err(|e| {
                if p.parse::<f64>().is_err() {
                    self.fail(format!("attribute '{key}' is '{text}': '{p}' is not a number"))
                } else {
                    e
                }
            })?;
        }
        Ok(Some(out))
    }

    fn origin(&self) -> Result<Origin, ModelError> {
        Ok(Origin {
            xyz: self.vec3("xyz", Some((MAX_LENGTH, "m")))?.unwrap_or_default(),
            rpy: self.vec3("rpy", None)?.unwrap_or_default(),
        })
    }
}

fn link_elem(name: &str) -> String {
    format!("link '{name}'")
}

fn joint_elem(name: &str) -> String {
    format!("joint '{name}'")
}

/// Parses a URDF document (see the module doc for what is read and checked). Errors carry the
/// line (`ModelError::line`) but no source; the caller adds it.
pub fn parse(xml: &str) -> Result<Document, ModelError> {
    let mut reader = quick_xml::Reader::from_str(xml);
    reader.config_mut().check_end_names = true;
    let mut lines = Lines { text: xml.as_bytes(), offset: 0, line: 1 };
    let mut stack: Vec<Open> = Vec::new();
    let mut doc = Document::default();
    let mut seen_robot = false;
    loop {
        let start = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => {
                let line = lines.at(reader.error_position() as usize);
                return Err(ModelError::new("document", format!("is not well-formed XML: {e}")).at_line(line));
            }
        };
        match event {
            Event::Start(e) if stack.is_empty() => {
                open_root(&e, lines.at(start), &mut seen_robot, &mut doc)?;
                stack.push(Open::Robot);
            }
            Event::Empty(e) if stack.is_empty() => open_root(&e, lines.at(start), &mut seen_robot, &mut doc)?,
            Event::Start(e) => {
                let line = lines.at(start);
                if stack.len() >= MAX_DEPTH {
                    return Err(ModelError::new(
                        "document",
                        format!("nests elements more than {MAX_DEPTH} deep; no URDF does (the reader stops here)"),
                    )
                    .at_line(line));
                }
                let open = open_element(&e, stack.last_mut(), line)?;
                stack.push(open);
            }
            Event::Empty(e) => {
                let line = lines.at(start);
                let open = open_element(&e, stack.last_mut(), line)?;
                close_element(open, stack.last_mut(), &mut doc)?;
            }
            Event::End(_) => {
                // quick-xml has checked that the end tag matches the open one.
                if let Some(open) = stack.pop() {
                    close_element(open, stack.last_mut(), &mut doc)?;
                }
            }
            Event::Text(t) if stack.is_empty() && !t.iter().all(u8::is_ascii_whitespace) => {
                let line = lines.at(start);
                return Err(ModelError::new("document", "has text outside the <robot> element").at_line(line));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !stack.is_empty() {
        let line = lines.at(xml.len());
        return Err(
            ModelError::new("document", "ends before its elements are closed (is the file cut short?)").at_line(line)
        );
    }
    if !seen_robot {
        return Err(ModelError::new("document", "has no <robot> element: it is not a URDF"));
    }
    Ok(doc)
}

/// The root element: it must be the one `<robot>`.
fn open_root(e: &BytesStart<'_>, line: usize, seen_robot: &mut bool, doc: &mut Document) -> Result<(), ModelError> {
    if e.name().as_ref() != b"robot" {
        let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        return Err(
            ModelError::new("document", format!("has <{name}> as its root element; a URDF's is <robot>")).at_line(line)
        );
    }
    if std::mem::replace(seen_robot, true) {
        return Err(ModelError::new("document", "has a second root element; a URDF has one <robot>").at_line(line));
    }
    doc.name = Attrs::of(e, "robot", line)?.get("name").unwrap_or_default().to_string();
    Ok(())
}

/// The element `e` (at `line`) inside `parent`: what to remember of it while it is open.
/// Children of `<inertial>` and `<joint>` are read whole here (their own children are skipped).
fn open_element(e: &BytesStart<'_>, parent: Option<&mut Open>, line: usize) -> Result<Open, ModelError> {
    let tag = e.name();
    let tag = tag.as_ref();
    let tag_str = || String::from_utf8_lossy(tag).into_owned();
    match parent {
        Some(Open::Robot) => match tag {
            b"link" => {
                let name = Attrs::of(e, "link", line)?.required("name")?.to_string();
                Ok(Open::Link(Link { name, line, inertial: None }))
            }
            b"joint" => {
                let attrs = Attrs::of(e, "joint", line)?;
                let name = attrs.required("name")?.to_string();
                let elem = joint_elem(&name);
                let attrs = Attrs { elem: &elem, line, pairs: attrs.pairs };
                let type_text = attrs.required("type")?;
                let kind = JointType::parse(type_text).ok_or_else(|| {
                    attrs.fail(format!(
                        "attribute 'type' is '{type_text}'; a joint is revolute, continuous, prismatic, fixed, floating, planar or spherical"
                    ))
                })?;
                Ok(Open::Joint(Box::new(PartialJoint {
                    name,
                    line,
                    kind,
                    origin: None,
                    parent: None,
                    child: None,
                    axis: None,
                    limit: None,
                    mimic: None,
                })))
            }
            _ => Ok(Open::Other),
        },
        Some(Open::Link(link)) if tag == b"inertial" && link.inertial.is_none() => {
            Ok(Open::Inertial(Box::new(PartialInertial {
                link: link.name.clone(),
                line,
                origin: None,
                mass: None,
                inertia: None,
            })))
        }
        Some(Open::Inertial(p)) => {
            let elem = format!("{} <inertial> <{}>", link_elem(&p.link), tag_str());
            let attrs = Attrs::of(e, &elem, line)?;
            match tag {
                b"origin" if p.origin.is_none() => p.origin = Some(attrs.origin()?),
                b"mass" if p.mass.is_none() => {
                    let text = attrs.required("value")?;
                    let m = attrs.number("value", text, None)?;
                    if !(0.0..=MAX_MASS).contains(&m) {
                        return Err(attrs.fail(format!(
                            "attribute 'value' gives mass {m:e} kg; a mass must be in [0, {MAX_MASS:e}] kg"
                        )));
                    }
                    p.mass = Some(m);
                }
                b"inertia" if p.inertia.is_none() => {
                    let mut i = [0.0; 6];
                    for (v, key) in i.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
                        *v = attrs.number(key, attrs.required(key)?, Some((MAX_INERTIA, "kg·m²")))?;
                    }
                    p.inertia = Some(i);
                }
                _ => {}
            }
            Ok(Open::Other)
        }
        Some(Open::Joint(j)) => {
            let elem = format!("{} <{}>", joint_elem(&j.name), tag_str());
            let attrs = Attrs::of(e, &elem, line)?;
            match tag {
                b"origin" if j.origin.is_none() => j.origin = Some(attrs.origin()?),
                b"parent" if j.parent.is_none() => j.parent = Some(attrs.required("link")?.to_string()),
                b"child" if j.child.is_none() => j.child = Some(attrs.required("link")?.to_string()),
                b"axis" if j.axis.is_none() => {
                    let xyz = attrs.vec3("xyz", Some((1e6, "")))?.unwrap_or([1.0, 0.0, 0.0]);
                    j.axis = Some((xyz, line));
                }
                b"limit" if j.limit.is_none() => {
                    let lower = attrs.optional_number("lower", 0.0)?;
                    let upper = attrs.optional_number("upper", 0.0)?;
                    let effort = attrs.number("effort", attrs.required("effort")?, None)?;
                    let velocity = attrs.number("velocity", attrs.required("velocity")?, None)?;
                    if lower > upper {
                        return Err(attrs.fail(format!("lower {lower} > upper {upper}")));
                    }
                    if effort < 0.0 || velocity < 0.0 {
                        return Err(attrs.fail(format!("effort {effort} and velocity {velocity} must be ≥ 0")));
                    }
                    j.limit = Some(Limit { line, lower, upper, effort, velocity });
                }
                b"mimic" if j.mimic.is_none() => j.mimic = Some(attrs.required("joint")?.to_string()),
                _ => {}
            }
            Ok(Open::Other)
        }
        _ => Ok(Open::Other),
    }
}

/// `open` has ended: a finished link or joint goes into `doc`, an `<inertial>` into its link.
fn close_element(open: Open, parent: Option<&mut Open>, doc: &mut Document) -> Result<(), ModelError> {
    match open {
        Open::Link(l) => doc.links.push(l),
        Open::Joint(j) => {
            let missing =
                |what: &str| ModelError::new(joint_elem(&j.name), format!("has no <{what} link=…>")).at_line(j.line);
            let parent = j.parent.clone().ok_or_else(|| missing("parent"))?;
            let child = j.child.clone().ok_or_else(|| missing("child"))?;
            let (axis, axis_line) = j.axis.unwrap_or(([1.0, 0.0, 0.0], j.line));
            doc.joints.push(Joint {
                name: j.name,
                line: j.line,
                kind: j.kind,
                origin: j.origin.unwrap_or_default(),
                parent,
                child,
                axis,
                axis_line,
                limit: j.limit,
                mimic: j.mimic,
            });
        }
        Open::Inertial(p) => {
            if let Some(Open::Link(link)) = parent {
                let elem = format!("{} <inertial>", link_elem(&link.name));
                let missing = |what: &str| ModelError::new(elem.clone(), format!("has no <{what}>")).at_line(p.line);
                let mass = p.mass.ok_or_else(|| missing("mass"))?;
                let inertia = p.inertia.ok_or_else(|| missing("inertia"))?;
                link.inertial = Some(Inertial { line: p.line, origin: p.origin.unwrap_or_default(), mass, inertia });
            }
        }
        Open::Robot | Open::Other => {}
    }
    Ok(())
}
