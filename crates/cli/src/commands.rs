//! One module per command; each exposes `run(..) -> anyhow::Result<Outcome>`.

pub(crate) mod completions;
pub(crate) mod envelope;
pub(crate) mod export_mission;
pub(crate) mod facility;
pub(crate) mod fk;
pub(crate) mod ik;
pub(crate) mod inspect;
pub(crate) mod jsonl;
pub(crate) mod man;
pub(crate) mod map;
pub(crate) mod report;
pub(crate) mod urdf;
pub(crate) mod verify;
