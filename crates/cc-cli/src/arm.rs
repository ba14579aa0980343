//! The options that pick one arm out of a URDF (`--base`, `--locked`), shared by `info` and
//! `bench`, and the loading itself.

use std::path::Path;

use cc_core::{ArmModel, InertiaPolicy, UrdfOptions};
use clap::Args;

use crate::Failure;

/// Which part of the URDF is the arm, besides its tip.
#[derive(Debug, Clone, Default, Args)]
pub struct ArmSelection {
    /// Base link of the arm (default: the URDF's root link).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// Lock a joint at a value (rad or m), e.g. `--locked panda_finger_joint1=0.02`; repeat for
    /// more. Movable joints off the base–tip path are locked at 0 unless given here.
    #[arg(long = "locked", value_name = "NAME=VALUE", value_parser = parse_locked)]
    pub locked: Vec<(String, f64)>,
    /// What to do with a moving body whose inertia no real body has (principal moments not
    /// satisfying the triangle inequality): `refuse` (default), `warn` (accept it, with a
    /// warning) or `fix` (replace it by the nearest physical inertia in the Frobenius norm).
    #[arg(long, value_name = "POLICY", default_value_t = InertiaPolicy::Refuse, value_parser = parse_inertia)]
    pub inertia: InertiaPolicy,
}

impl ArmSelection {
    /// The core's options for this selection.
    pub fn options(&self) -> UrdfOptions {
        UrdfOptions {
            base_link: self.base.clone(),
            locked_joints: self.locked.clone(),
            inertia: self.inertia,
            ..UrdfOptions::default()
        }
    }

    /// Is `joint` locked by the user?
    pub fn is_locked(&self, joint: &str) -> bool {
        self.locked.iter().any(|(name, _)| name == joint)
    }
}

/// Reads the arm from `path`, base (or root) to `tip`, and prints its warnings (an inertia
/// accepted or fixed) to stderr. Errors are the core's, which name the file, the line, the
/// element and the reason.
pub fn load(path: &Path, tip: &str, selection: &ArmSelection) -> Result<ArmModel, Failure> {
    let model = ArmModel::from_urdf_file(path, tip, &selection.options())?;
    print_warnings(&model);
    Ok(model)
}

/// Prints a model's build warnings to stderr, one a line.
pub fn print_warnings(model: &ArmModel) {
    for w in model.warnings() {
        eprintln!("warning: {w}");
    }
}

fn parse_inertia(s: &str) -> Result<InertiaPolicy, String> {
    s.parse()
}

/// Parses `NAME=VALUE` (the last `=` splits; VALUE a finite number).
fn parse_locked(s: &str) -> Result<(String, f64), String> {
    let Some((name, value)) = s.rsplit_once('=') else {
        return Err(format!("'{s}' is not NAME=VALUE"));
    };
    if name.is_empty() {
        return Err(format!("'{s}' has no joint name before '='"));
    }
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok((name.to_string(), v)),
        _ => Err(format!("'{value}' (for joint '{name}') is not a finite number")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locked_values_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_locked("finger=0.02"), Ok(("finger".to_string(), 0.02)));
        assert_eq!(parse_locked("a=b=-1e-3"), Ok(("a=b".to_string(), -1e-3)));
        assert!(parse_locked("finger").is_err());
        assert!(parse_locked("=1").is_err());
        assert!(parse_locked("finger=nan").is_err());
        assert!(parse_locked("finger=wide").is_err());
    }
}
