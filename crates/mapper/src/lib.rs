//! The RAFFAELLO trajectory-mapping method (thesis sec. 2.3).
//!
//! Pipeline: [`mission`] (readers, embedded Itokawa scenario) → [`preprocess`] (legs in the
//! Sun-fixed frame {S}, scaled) → [`core`] (x → both robots' joint trajectories) →
//! optimiser → [`validation`] → plan export.
#![deny(missing_docs)]

pub mod mission;
pub mod input_error;
pub mod ccsds;
pub mod leg;
pub mod eval;
pub mod camera;
pub mod facility;
pub mod qp;
pub mod sqp;
pub mod plan;
