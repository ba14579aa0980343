//! Shared helpers for the integration tests: a seeded RNG, random serial chains, the shipped
//! models, and finite-difference utilities.

pub mod chain;
pub mod pseudovelocity;

use std::path::PathBuf;

use cc_core::arm::model::{ArmParts, DEFAULT_GRAVITY};
use cc_core::spatial::rotation_from_rpy;
use cc_core::{ArmModel, Frame, Inertia, Joint, JointKind, JointLimits, Se3, UrdfOptions};
use nalgebra::{Matrix3, Vector3};

/// SplitMix64: small, seeded, reproducible.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// A vector of `n` uniform entries.
    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    /// A 3-vector with uniform entries.
    pub fn vec3(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(self.uniform(lo, hi), self.uniform(lo, hi), self.uniform(lo, hi))
    }
    /// A random rotation (from random roll-pitch-yaw).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let pi = std::f64::consts::PI;
        rotation_from_rpy([self.uniform(-pi, pi), self.uniform(-pi, pi), self.uniform(-pi, pi)])
    }
    /// A random rigid transform with translation entries in ±`reach`.
    pub fn pose(&mut self, reach: f64) -> Se3 {
        Se3::new(self.rotation(), self.vec3(-reach, reach))
    }
    /// A random physical body inertia: principal moments `(y+z, x+z, x+y)` always satisfy the
    /// triangle inequality.
    pub fn inertia(&mut self) -> Inertia {
        let m = self.uniform(0.2, 5.0);
        let (x, y, z) = (self.uniform(0.001, 0.05), self.uniform(0.001, 0.05), self.uniform(0.001, 0.05));
        let r = self.rotation();
        let i = r * Matrix3::from_diagonal(&Vector3::new(y + z, x + z, x + y)) * r.transpose();
        Inertia::new(m, self.vec3(-0.2, 0.2), i * m)
    }
}

/// A random serial chain of `n` joints (revolute and prismatic mixed, arbitrary axes, random
/// placements, base pose and tool offset).
pub fn random_chain(rng: &mut Rng, n: usize) -> ArmModel {
    let mut joints = Vec::new();
    let mut bodies = Vec::new();
    let mut frames = vec![Frame { name: "base".into(), body: None, placement: Se3::identity(), parent: None }];
    for i in 0..n {
        let kind = if rng.uniform(0.0, 1.0) < 0.25 { JointKind::Prismatic } else { JointKind::Revolute };
        joints.push(Joint {
            name: format!("j{i}"),
            link: format!("l{i}"),
            kind,
            axis: rng.vec3(-1.0, 1.0),
            placement: rng.pose(0.4),
            limits: JointLimits::default(),
        });
        bodies.push(rng.inertia());
        frames.push(Frame { name: format!("l{i}"), body: Some(i), placement: Se3::identity(), parent: Some(i) });
    }
    frames.push(Frame { name: "tool".into(), body: Some(n - 1), placement: rng.pose(0.2), parent: Some(n) });
    let tool_frame = frames.len() - 1;
    ArmModel::from_parts(ArmParts {
        name: format!("random{n}"),
        base_link: "base".into(),
        base_pose: rng.pose(1.0),
        joints,
        bodies,
        frames,
        tool_frame,
        gravity: DEFAULT_GRAVITY,
    })
    .expect("random chains are valid by construction")
}

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A shipped model: `("ur5", "tool0")` or `("panda", tip)`.
pub fn shipped(name: &str) -> ArmModel {
    let (file, tip) = match name {
        "ur5" => ("models/ur5.urdf", "tool0"),
        "panda" => ("models/panda.urdf", PANDA_TIP),
        other => panic!("no shipped model {other}"),
    };
    ArmModel::from_urdf_file(repo_root().join(file), tip, &UrdfOptions::default()).expect("shipped model loads")
}

/// A scenario from TOML `text` whose URDF paths resolve, by file name, to the embedded UR5 and
/// Panda; the error as text.
pub fn scenario_from_text(text: &str) -> Result<cc_core::io::scenario::Scenario, String> {
    use cc_core::io::scenario::{EMBEDDED_URDFS, Scenario};
    Scenario::from_str_with(text, "test.toml", &|p: &str| {
        let file = std::path::Path::new(p).file_name().and_then(|f| f.to_str()).unwrap_or(p).to_string();
        EMBEDDED_URDFS
            .iter()
            .find(|(n, _)| *n == file)
            .map(|(n, t)| (n.to_string(), t.to_string()))
            .ok_or_else(|| format!("no file '{p}'"))
    })
    .map_err(|e| e.to_string())
}

/// The Panda model's TCP link.
pub const PANDA_TIP: &str = "panda_hand_tcp";

/// Every model the property tests run on: the shipped arms and random chains of 1–8 joints.
pub fn test_models() -> Vec<ArmModel> {
    let mut rng = Rng::new(7);
    let mut out = vec![shipped("ur5"), shipped("panda")];
    for n in 1..=8 {
        for _ in 0..3 {
            out.push(random_chain(&mut rng, n));
        }
    }
    out
}

/// `‖a − b‖∞ ≤ tol · max(1, ‖b‖∞)`, with a message naming the quantity.
pub fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err <= tol * scale, "{what}: error {err:.3e} > {tol:.1e} × {scale:.3e}\n got {a:?}\nwant {b:?}");
}
