//! The RAFFAELLO trajectory-mapping method (thesis sec. 2.3).
//!
//! Pipeline: [`mission`] (readers, embedded Itokawa scenario) → [`preprocess`] (legs in the
//! Sun-fixed frame {S}, scaled) → [`core`] (x → both robots' joint trajectories) →
//! optimiser → [`validation`] → plan export.
#![deny(missing_docs)]

pub mod mission;
pub mod input_error;
pub mod ccsds;
pub mod csv_mission;
pub mod itokawa;
pub mod export;
pub mod preprocess;
pub mod leg;
pub mod eval;
pub mod camera;
pub mod facility;
pub mod core;
pub mod validation;
pub mod qp;
pub mod sqp;
pub mod collision;
pub mod constraints;
pub mod cost;
pub mod legs;
pub mod plan;
