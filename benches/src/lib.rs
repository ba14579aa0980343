//! Benchmark support (the benches are in `benches/`): the shipped arms and random states from a
//! fixed seed.
//!
//! The generator and the draw order are the same as `closedchain bench` and
//! `benches/pinocchio/bench_pinocchio.cpp`, so all three time the same joint states.

use std::path::PathBuf;

use cc_core::{ArmModel, ModelError, UrdfOptions};

/// The seed of every benchmark's states.
pub const SEED: u64 = 0x5EED;

/// How many states a benchmark cycles through.
pub const POOL: usize = 64;

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, and good enough for benchmark inputs.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// One joint state: `q` (rad or m), `q̇`, `q̈`, each of length N.
#[derive(Debug, Clone)]
pub struct State {
    /// Joint positions, uniform in `[−π, π)`.
    pub q: Vec<f64>,
    /// Joint velocities, uniform in `[−1, 1)`.
    pub qd: Vec<f64>,
    /// Joint accelerations, uniform in `[−1, 1)`.
    pub qdd: Vec<f64>,
}

/// `count` states of an `n`-joint arm: per state, all of `q`, then `q̇`, then `q̈`.
pub fn random_states(n: usize, count: usize, seed: u64) -> Vec<State> {
    let mut rng = SplitMix64::new(seed);
    (0..count)
        .map(|_| {
            let q = (0..n).map(|_| rng.range(-std::f64::consts::PI, std::f64::consts::PI)).collect();
            let qd = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let qdd = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            State { q, qd, qdd }
        })
        .collect()
}

/// An arm shipped in `models/`.
#[derive(Debug, Clone, Copy)]
pub struct ShippedArm {
    /// Short name, the benchmark group (`ur5/rnea`).
    pub name: &'static str,
    /// File name under `models/`.
    pub file: &'static str,
    /// Tool link.
    pub tip: &'static str,
}

/// The arms shipped with the project.
pub const SHIPPED_ARMS: [ShippedArm; 2] = [
    ShippedArm { name: "ur5", file: "ur5.urdf", tip: "tool0" },
    ShippedArm { name: "panda", file: "panda.urdf", tip: "panda_hand_tcp" },
];

/// The workspace's `models/` folder.
pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("models")
}

impl ShippedArm {
    /// Path of the URDF.
    pub fn path(&self) -> PathBuf {
        models_dir().join(self.file)
    }

    /// Reads the arm (root to [`ShippedArm::tip`], default options).
    pub fn load(&self) -> Result<ArmModel, ModelError> {
        ArmModel::from_urdf_file(self.path(), self.tip, &UrdfOptions::default())
    }
}

/// A closed chain of two shipped arms and the states its benchmarks cycle through.
pub mod pair {
    use cc_core::chain::ClosedChainModel;
    use cc_core::{DistributionSpec, ModelError, Se3};
    use cc_tests::chain::{chain_of, random_states};

    use super::{SEED, SHIPPED_ARMS, ShippedArm, SplitMix64};

    /// How many states a closed-chain benchmark cycles through (IK per state makes the set-up
    /// slow).
    pub const POOL: usize = 16;

    /// Consistent states `(q, q̇)` of a chain (assembled by IK at random object poses near the
    /// nominal one, `q̇` in null(A); `cc_tests::chain::random_states` with [`SEED`]) and random
    /// torques uniform in `[−5, 5)` N·m (SplitMix64 from [`SEED`]).
    #[derive(Debug, Clone)]
    pub struct Pool {
        /// Joint positions, one vector (length N) per state.
        pub q: Vec<Vec<f64>>,
        /// Joint rates.
        pub qd: Vec<Vec<f64>>,
        /// Joint torques.
        pub tau: Vec<Vec<f64>>,
    }

    /// The pair `names` as the tests build it (`cc_tests::chain::chain_of`: bases 0.75 m from a
    /// 3 kg box, tools 45° down into its faces) with the non-squeezing load distribution, equal
    /// shares.
    pub fn chain(names: [&str; 2]) -> Result<ClosedChainModel, ModelError> {
        let base = chain_of(&names, DistributionSpec::example3());
        let spec = DistributionSpec::non_squeezing(&[0.5, 0.5], base.object().inertia(), base.object().mass());
        base.with_distribution(spec)
    }

    /// [`POOL`] states of `model`.
    pub fn pool(model: &ClosedChainModel) -> Pool {
        let states = random_states(model, POOL, SEED);
        let mut rng = SplitMix64::new(SEED);
        let tau = (0..POOL).map(|_| (0..model.dof()).map(|_| rng.range(-5.0, 5.0)).collect()).collect();
        let (q, qd) = states.into_iter().unzip();
        Pool { q, qd, tau }
    }

    /// The shipped arm called `name`.
    pub fn shipped_arm(name: &str) -> Option<ShippedArm> {
        SHIPPED_ARMS.iter().copied().find(|a| a.name == name)
    }

    /// `R` row by row, then `t`: 12 numbers.
    pub fn se3_numbers(x: &Se3) -> [f64; 12] {
        let (r, t) = (&x.rotation, &x.translation);
        [
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            t.x,
            t.y,
            t.z,
        ]
    }
}

#[cfg(test)]
#[allow(clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_reference_sequence() {
        // First outputs of SplitMix64 seeded with 0 (Vigna's reference implementation).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn states_are_reproducible_and_in_range() {
        let a = random_states(7, 8, SEED);
        let b = random_states(7, 8, SEED);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.q, y.q);
            assert!(x.q.iter().all(|v| v.abs() <= std::f64::consts::PI));
            assert!(x.qd.iter().chain(&x.qdd).all(|v| v.abs() <= 1.0));
        }
    }

    #[test]
    fn shipped_arms_load() {
        for arm in SHIPPED_ARMS {
            if let Err(e) = arm.load() {
                panic!("{}: {e}", arm.name);
            }
        }
    }
}

/// Runs `call(k)` for `k in 0..count` in batches of 100, returning (min, median) ns per call.
pub fn timed(count: usize, mut call: impl FnMut(usize)) -> (f64, f64) {
    let batch = 100;
    let mut per_call = Vec::with_capacity(count / batch + 1);
    let mut k = 0;
    while k < count {
        let t0 = std::time::Instant::now();
        for _ in 0..batch {
            call(k);
            k += 1;
        }
        per_call.push(t0.elapsed().as_nanos() as f64 / batch as f64);
    }
    per_call.sort_by(f64::total_cmp);
    (per_call.first().copied().unwrap_or(f64::NAN), per_call.get(per_call.len() / 2).copied().unwrap_or(f64::NAN))
}
