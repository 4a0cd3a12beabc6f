//! Which physics engine stands in for the world of a run. The lab builds the task's
//! [`Scene`](touchfit_sim::Scene) and asks an [`Engine`] for a [`SimWorld`] of it; rapier
//! ([`Rapier`], the default) is built in, MuJoCo comes from the touchfit-mujoco crate (its
//! `engine` feature), which implements the same trait. Everything else of a run (the
//! executor, the logs, the release, the seat test, the report) is the same code on every
//! engine.

use crate::LabError;
use std::sync::Arc;
use touchfit_sim::{Scene, SimRobot, SimWorld};

/// A physics engine: makes the simulated world of a scene.
pub trait Engine: Send + Sync {
    /// The engine's name (`rapier`, `mujoco`): in reports and output folders.
    fn name(&self) -> &'static str;
    /// The world of `scene`: the arm at `scene.q0` at rest, the held part, the fixed parts at
    /// their true poses and the table.
    fn world(&self, scene: &Scene) -> Result<Box<dyn SimWorld>, LabError>;
}

/// rapier3d-f64, the touchfit-sim backend.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rapier;

impl Engine for Rapier {
    fn name(&self) -> &'static str {
        "rapier"
    }
    fn world(&self, scene: &Scene) -> Result<Box<dyn SimWorld>, LabError> {
        Ok(Box::new(SimRobot::new(scene)?))
    }
}

/// rapier with the arm's own chain dynamics stepping free space
/// ([`touchfit_sim::FreeSpaceDynamics::Chain`]): rapier's multibody steps every tick with a
/// contact in reach. The same world in a fraction of the time where the arm moves free; its
/// runs are not rapier's bit for bit (docs/sim.md).
#[derive(Debug, Clone, Copy, Default)]
pub struct RapierChain;

impl Engine for RapierChain {
    fn name(&self) -> &'static str {
        "rapier-chain"
    }
    fn world(&self, scene: &Scene) -> Result<Box<dyn SimWorld>, LabError> {
        let mut scene = scene.clone();
        scene.physics.free_space = touchfit_sim::FreeSpaceDynamics::Chain;
        Ok(Box::new(SimRobot::new(&scene)?))
    }
}

/// A shared engine for run options: cheap to clone, rapier by default.
#[derive(Clone)]
pub struct EngineRef(pub Arc<dyn Engine>);

impl EngineRef {
    /// Wraps an engine.
    pub fn new(engine: impl Engine + 'static) -> EngineRef {
        EngineRef(Arc::new(engine))
    }
    /// The engine's name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.0.name()
    }
    /// The world of `scene` (see [`Engine::world`]).
    pub fn world(&self, scene: &Scene) -> Result<Box<dyn SimWorld>, LabError> {
        self.0.world(scene)
    }
}

impl Default for EngineRef {
    fn default() -> Self {
        EngineRef::new(Rapier)
    }
}

impl std::fmt::Debug for EngineRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("EngineRef").field(&self.name()).finish()
    }
}

/// The output folder of an engine's runs under a demo's or comparison's folder: the default
/// engine writes at `out` itself (the layout without a second engine), another under
/// `out/<engine>`.
#[must_use]
pub fn engine_dir(out: &std::path::Path, engine: &str) -> std::path::PathBuf {
    if engine == Rapier.name() {
        out.to_path_buf()
    } else {
        out.join(engine)
    }
}
