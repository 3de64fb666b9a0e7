//! The RAFFAELLO trajectory-mapping method (thesis sec. 2.3).
//!
//! Pipeline: [`mission`] (readers, embedded Itokawa scenario) → [`preprocess`] (legs in the
//! Sun-fixed frame {S}, scaled) → [`core`] (x → both robots' joint trajectories) →
//! optimiser → [`validation`] → plan export.
#![deny(missing_docs)]

pub mod camera;
pub mod ccsds;
pub mod collision;
pub mod constraints;
pub mod core;
pub mod cost;
pub mod csv_mission;
pub mod eval;
pub mod export;
pub mod facility;
pub mod input_error;
pub mod itokawa;
pub mod leg;
pub mod legs;
pub mod mission;
pub mod plan;
pub mod plausibility;
pub mod preprocess;
pub mod qp;
pub mod sqp;
pub mod validation;
pub mod verify;
