//! The RAFFAELLO trajectory-mapping method (thesis sec. 2.3): a spacecraft's proximity
//! trajectory around an asteroid, turned into joint-space plans of two Yaskawa GP12 that
//! reproduce it in the laboratory (camera on GP12₁, asteroid mock-up on GP12₂, a lamp as the
//! Sun).
//!
//! # Pipeline
//!
//! | step | module | thesis |
//! | --- | --- | --- |
//! | read the mission (CCSDS OEM/AEM, CSV, the embedded Itokawa scenario) | [`mission`] | — (the inputs) |
//! | legs in the Sun-fixed frame {S}, scaled by δ_L and δ_T | [`preprocess`], [`leg`] | 2.3.2 |
//! | x = (x₁, x₂, x₃) → both robots' joint trajectories | [`placement`], [`mapping`] | 2.3.1, 2.3.3 |
//! | the constraints (limits, reach, room, robot–robot, lamp) | [`constraints`] | eq. 2.24 |
//! | cost, SQP on Clarabel QPs, slicer, certification | [`optimise`] | 2.3.3 |
//! | the mission reproduced? (positions, attitudes, Sun, pixels) | [`validation`] | 2.3.4 |
//! | ramps from rest into each leg and back to rest | [`session`] | — |
//! | the plan file (MCAP: ROS 2 messages, goals per controller, Foxglove scene) | [`plan`] | — |
//! | every sample and the motion between samples re-checked | [`verify`] | — |
//! | the cell as a URDF (RViz, MoveIt, `robot_state_publisher`) | [`urdf`] | — |
//!
//! [`run::map`] runs the whole pipeline; the room, robots and lamp are a [`facility::Facility`].
//!
//! # Example
//!
//! Map the first three hours of the embedded mission in the embedded facility, write the plan
//! into memory and verify it:
//!
//! ```
//! use raffaello_mapper::facility::Facility;
//! use raffaello_mapper::mission::itokawa;
//! use raffaello_mapper::run::{self, MapSettings};
//! use raffaello_mapper::{plan, verify};
//!
//! let mut mission = itokawa::mission().clone();
//! mission.samples.truncate(121); // 90 s sampling: three hours
//! let facility = Facility::raffaello();
//! let settings = MapSettings::for_facility(&facility);
//! let run = run::map(&mission, &facility, &settings, None)?;
//! assert!(run.left_out().next().is_none());
//!
//! let (bytes, _) = plan::encode(&run.plan)?;
//! let report = verify::verify_plan(&plan::read(&bytes)?, &run.facility, 250.0)?;
//! assert!(report.violations.is_empty());
//! assert_eq!(run.coverage().mapped, mission.samples.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `crates/mapper/examples/service.rs` does the same for the whole mission and writes the
//! file; its plan is byte-identical to `raffaello-map map`'s.
#![deny(missing_docs)]

pub mod camera;
pub mod constraints;
pub mod envelope;
pub mod facility;
pub mod geometry;
pub mod lamp;
pub mod leg;
pub mod mapping;
pub mod mission;
pub mod optimise;
pub mod placement;
pub mod plan;
pub mod preprocess;
pub mod run;
pub mod scale;
pub mod session;
#[doc(hidden)]
pub mod testing;
pub mod urdf;
pub mod validation;
pub mod verify;
