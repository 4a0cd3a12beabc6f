//! `--engine`: which physics engine stands in for the world of `run`, `demo`, `sweep` and
//! `bench`. rapier is always there, and so is `rapier-chain` (rapier with the arm's own chain
//! dynamics stepping free space, docs/sim.md); MuJoCo needs the `mujoco` feature and its library
//! (`bash scripts/setup-mujoco.sh`, then `cargo build --release --features mujoco`; see
//! docs/engines.md).

use anyhow::{bail, Result};
use touchfit_lab::{EngineRef, Rapier, RapierChain};

/// The engines `--engine` names.
pub const ENGINE_NAMES: [&str; 3] = ["rapier", "rapier-chain", "mujoco"];

/// The engine called `name`.
pub fn engine(name: &str) -> Result<EngineRef> {
    match name {
        "rapier" => Ok(EngineRef::new(Rapier)),
        "rapier-chain" => Ok(EngineRef::new(RapierChain)),
        "mujoco" => mujoco(),
        other => bail!(
            "--engine {other:?}: not an engine (known: {})",
            ENGINE_NAMES.join(", ")
        ),
    }
}

/// `--engine` of the demo: one engine, or `both` (rapier, then MuJoCo).
pub fn engines(arg: &str) -> Result<Vec<EngineRef>> {
    if arg == "both" {
        Ok(vec![engine("rapier")?, engine("mujoco")?])
    } else {
        Ok(vec![engine(arg)?])
    }
}

#[cfg(feature = "mujoco")]
fn mujoco() -> Result<EngineRef> {
    Ok(EngineRef::new(touchfit_mujoco::Mujoco))
}

#[cfg(not(feature = "mujoco"))]
fn mujoco() -> Result<EngineRef> {
    bail!(
        "--engine mujoco: this touchfit was built without MuJoCo; fetch the library with \
         `bash scripts/setup-mujoco.sh` and build with `--features mujoco` (docs/engines.md)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_or_say_why_not() {
        assert_eq!(engine("rapier").unwrap().name(), "rapier");
        let e = engine("bullet").unwrap_err().to_string();
        assert!(
            e.contains("bullet") && e.contains("rapier, rapier-chain, mujoco"),
            "{e}"
        );
        assert_eq!(engine("rapier-chain").unwrap().name(), "rapier-chain");
        match (engine("mujoco"), cfg!(feature = "mujoco")) {
            (Ok(m), true) => {
                assert_eq!(m.name(), "mujoco");
                let both: Vec<&str> = engines("both")
                    .unwrap()
                    .iter()
                    .map(EngineRef::name)
                    .collect();
                assert_eq!(both, ["rapier", "mujoco"]);
            }
            (Err(e), false) => {
                let e = e.to_string();
                assert!(
                    e.contains("setup-mujoco.sh") && e.contains("--features mujoco"),
                    "{e}"
                );
                assert!(engines("both").is_err());
            }
            (r, built) => panic!("built with MuJoCo: {built}, but --engine mujoco gave {r:?}"),
        }
    }
}
