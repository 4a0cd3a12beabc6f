//! touchfit-lab: what an experiment with touchfit needs that is neither the method nor the
//! terminal. The simulated scene of a task ([`scene_for`]), one scored run ([`run()`]) with
//! its logs and its typed report, the release of A at the end of a run ([`release`]) and
//! the physical seat test from the simulator's truth ([`seat_at_rest`]), the
//! failure classification of a run ([`classify`]), the demo table ([`demo`]), sweeps with
//! resume, bins and Wilson intervals ([`sweep`]), and the statistics ([`stats`]).
//!
//! Only this crate and the simulator see the truth: the executor in `touchfit` receives a
//! [`Task`](touchfit::task::Task) and a robot, never a [`Truth`](touchfit::task::Truth).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod breakdown;
pub mod demo;
mod engine;
mod error;
pub mod files;
pub mod logs;
mod pair;
mod pool;
pub mod release;
pub mod report;
mod run;
mod scene;
mod scored;
pub mod seat;
pub mod stats;
pub mod sweep;

pub use breakdown::{classify, Breakdown};
pub use engine::{engine_dir, Engine, EngineRef, Rapier, RapierChain};
pub use error::LabError;
pub use pair::{run_pair, RunPair};
pub use pool::{worker_pool, MAX_JOBS};
pub use run::{require_goal, run, ForceSample, RunFailure, RunOptions, RunOutcome, StepSpan};
pub use scene::{plant_seed, scene_for};
pub use scored::{ContactKind, FirstContacts, Scored, TRUTH_EVERY};
pub use seat::{pose_error, seat, seat_at_rest, NotSeated, RestSeat, Seat};
/// The plant profiles a run may simulate (from the simulator crate).
pub use touchfit_sim::{PlantError, PlantProfile};
