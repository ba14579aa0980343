//! `closedchain info`: the chain a URDF gives for a base and a tip.
//!
//! Prints the base link, each movable joint (type, axis in its body frame, position / velocity /
//! effort limits) with the body it moves and that body's merged mass (fixed and locked links
//! folded in, as the core models it), the tip, the number of degrees of freedom and the total
//! moving mass. Without `--tip`, a URDF whose movable joints all lie on one path gets its
//! deepest leaf link as tip; otherwise the leaf links are listed and `--tip` is asked for.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cc_core::{ArmModel, JointKind, JointLimits};
use clap::Args;

use crate::arm::{self, ArmSelection};
use crate::{Failure, emit};

/// Arguments of `closedchain info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The robot's URDF file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Tool (tip) link; default: the deepest leaf link, when the URDF is a single chain.
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    #[command(flatten)]
    pub selection: ArmSelection,
}

/// `closedchain info`.
pub fn run(args: &InfoArgs) -> Result<(), Failure> {
    let (tip, chosen) = match &args.tip {
        Some(tip) => (tip.clone(), false),
        None => (default_tip(&args.file, &args.selection)?, true),
    };
    let model = arm::load(&args.file, &tip, &args.selection)?;
    emit(&describe(&model, &args.file, chosen))
}

/// The report.
fn describe(model: &ArmModel, file: &Path, tip_chosen: bool) -> String {
    let mut out = String::new();
    let body_link = |b: Option<usize>| match b {
        Some(b) => model.joints()[b].link.as_str(),
        None => model.base_link(),
    };
    // Links merged into each body (and fixed to the base), besides the body's own link.
    let mut merged: HashMap<Option<usize>, Vec<&str>> = HashMap::new();
    for f in model.frames() {
        if f.name != body_link(f.body) {
            merged.entry(f.body).or_default().push(&f.name);
        }
    }
    let also = |b: Option<usize>| match merged.get(&b) {
        Some(links) => format!(" (with {})", links.join(", ")),
        None => String::new(),
    };

    let _ = writeln!(out, "robot {}  ({})", model.name(), file.display());
    let _ = writeln!(out, "base {}{}", model.base_link(), also(None));
    for (i, (joint, body)) in model.joints().iter().zip(model.bodies()).enumerate() {
        let a = &joint.axis;
        let _ = writeln!(
            out,
            "  joint {} {}: {}, axis ({}, {}, {}), {}",
            i + 1,
            joint.name,
            kind_name(joint.kind, &joint.limits),
            num(a.x),
            num(a.y),
            num(a.z),
            limits_text(joint.kind, &joint.limits)
        );
        let _ = writeln!(out, "    body {} {}: mass {} kg{}", i + 1, joint.link, num(body.mass), also(Some(i)));
    }
    let tool = model.tool();
    let on = match tool.body {
        Some(b) => format!("on body {} {}", b + 1, body_link(Some(b))),
        None => "on the base".to_string(),
    };
    let chosen = if tip_chosen { ", chosen as the deepest leaf; --tip to change" } else { "" };
    let _ = writeln!(out, "tip {} ({on}{chosen})", model.tip_link());
    let _ = writeln!(out, "dof {}", model.dof());
    let _ = writeln!(out, "total mass {} kg (moving bodies; the base is not counted)", num(model.total_mass()));
    out
}

fn kind_name(kind: JointKind, limits: &JointLimits) -> &'static str {
    match kind {
        JointKind::Revolute if limits.lower == f64::NEG_INFINITY && limits.upper == f64::INFINITY => "continuous",
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

fn limits_text(kind: JointKind, l: &JointLimits) -> String {
    let (q, v, e) = match kind {
        JointKind::Revolute => ("rad", "rad/s", "N·m"),
        JointKind::Prismatic => ("m", "m/s", "N"),
    };
    let position = if l.lower.is_finite() || l.upper.is_finite() {
        format!("q in [{}, {}] {q}", num(l.lower), num(l.upper))
    } else {
        "no position limits".to_string()
    };
    let velocity = if l.velocity.is_finite() { format!("|qd| <= {} {v}", num(l.velocity)) } else { String::new() };
    let effort = if l.effort.is_finite() { format!("|tau| <= {} {e}", num(l.effort)) } else { String::new() };
    [position, velocity, effort].into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join(", ")
}

/// A number rounded to 6 significant digits, in its shortest form (`150`, `3.7`, `6.28319`).
pub(crate) fn num(x: f64) -> String {
    let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(x);
    if rounded == 0.0 { "0".to_string() } else { format!("{rounded}") }
}

/// The tip when none is given: the deepest leaf link below the base, when every movable joint
/// there lies on the path to it. Otherwise a message listing the leaf links.
///
/// The URDF is parsed here only to see its tree; any problem with it (unreadable, malformed,
/// not a tree, unknown base) is left to the core, whose message names the file, the element
/// and the reason.
fn default_tip(file: &Path, selection: &ArmSelection) -> Result<String, Failure> {
    let core_error = |tip: &str, fallback: &str| match arm::load(file, tip, selection) {
        Err(e) => e,
        Ok(_) => Failure(format!("{}: {fallback}", file.display())),
    };
    let Ok(xml) = cc_core::arm::urdf_document::read_text(file) else {
        return Err(core_error("", "cannot be read"));
    };
    let Ok(robot) = cc_core::arm::urdf_document::parse(&xml) else {
        return Err(core_error("", "is not valid URDF"));
    };
    let tree = match LinkTree::new(&robot, selection) {
        Some(tree) => tree,
        None => return Err(core_error(robot.links.first().map_or("", |l| l.name.as_str()), "is not a tree")),
    };
    let base = match &selection.base {
        Some(name) => match tree.index.get(name.as_str()) {
            Some(&b) => b,
            None => return Err(core_error(name, &format!("base link '{name}' does not exist"))),
        },
        None => tree.root,
    };
    let leaves = tree.leaves_below(base);
    let movable_total = tree.movable_below(base);
    // Leaves whose path from the base holds every movable joint below the base.
    let covering: Vec<&Leaf> = leaves.iter().filter(|l| l.movable == movable_total).collect();
    let deepest = covering.iter().map(|l| l.depth).max();
    let best: Vec<&&Leaf> = covering.iter().filter(|l| Some(l.depth) == deepest).collect();
    if let [only] = best.as_slice() {
        return Ok(robot.links[only.link].name.clone());
    }
    let mut listed: Vec<&Leaf> = leaves.iter().filter(|l| l.movable > 0).collect();
    if listed.is_empty() {
        listed = leaves.iter().collect();
    }
    let names: Vec<String> = listed
        .iter()
        .map(|l| format!("{} ({} movable joints from the base)", robot.links[l.link].name, l.movable))
        .collect();
    let why = if best.len() > 1 { "several leaf links are equally deep" } else { "the URDF branches" };
    Err(Failure(format!(
        "{}: {why} below base link '{}'; choose the tip with --tip LINK. Leaf links: {}",
        file.display(),
        robot.links[base].name,
        names.join(", ")
    )))
}

/// A leaf link: its index, joints from the base, and how many of them are movable (not fixed,
/// not locked).
struct Leaf {
    link: usize,
    depth: usize,
    movable: usize,
}

/// Parent → child structure of a URDF, enough to find leaves.
struct LinkTree<'a> {
    index: HashMap<&'a str, usize>,
    /// Per link, `(child link, joint is movable)` of each joint it is the parent of.
    children: Vec<Vec<(usize, bool)>>,
    root: usize,
}

impl<'a> LinkTree<'a> {
    /// `None` when the links and joints do not form one tree (the core then says why).
    fn new(robot: &'a cc_core::arm::urdf_document::Document, selection: &ArmSelection) -> Option<Self> {
        let n = robot.links.len();
        let mut index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if index.insert(l.name.as_str(), i).is_some() {
                return None;
            }
        }
        let mut children = vec![Vec::new(); n];
        let mut has_parent = vec![false; n];
        for j in &robot.joints {
            let (&p, &c) = (index.get(j.parent.as_str())?, index.get(j.child.as_str())?);
            if std::mem::replace(&mut has_parent[c], true) {
                return None;
            }
            let movable = j.kind != cc_core::arm::urdf_document::JointType::Fixed && !selection.is_locked(&j.name);
            children[p].push((c, movable));
        }
        let roots: Vec<usize> = (0..n).filter(|&l| !has_parent[l]).collect();
        let [root] = roots.as_slice() else {
            return None;
        };
        let tree = LinkTree { index, children, root: *root };
        // One root and one parent per link: a tree exactly when every link is reached from the
        // root (a cycle cannot be).
        (tree.count_below(*root) == n).then_some(tree)
    }

    fn count_below(&self, base: usize) -> usize {
        let mut count = 0;
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            count += 1;
            stack.extend(self.children[l].iter().map(|&(c, _)| c));
            if count > self.children.len() {
                break;
            }
        }
        count
    }

    fn movable_below(&self, base: usize) -> usize {
        let mut count = 0;
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            for &(c, movable) in &self.children[l] {
                count += usize::from(movable);
                stack.push(c);
            }
        }
        count
    }

    fn leaves_below(&self, base: usize) -> Vec<Leaf> {
        let mut leaves = Vec::new();
        let mut stack = vec![(base, 0usize, 0usize)];
        let mut visited = 0;
        while let Some((l, depth, movable)) = stack.pop() {
            visited += 1;
            if visited > self.children.len() {
                break;
            }
            if self.children[l].is_empty() {
                leaves.push(Leaf { link: l, depth, movable });
            }
            for &(c, m) in &self.children[l] {
                stack.push((c, depth + 1, movable + usize::from(m)));
            }
        }
        leaves.sort_by_key(|l| l.link);
        leaves
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(3.7), "3.7");
        assert_eq!(num(150.0), "150");
        assert_eq!(num(-2.8973), "-2.8973");
        assert_eq!(num(std::f64::consts::TAU), "6.28319");
        assert_eq!(num(1.2345678e-4), "0.000123457");
    }
}
