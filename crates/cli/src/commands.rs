//! One module per command; each exposes `run(..) -> anyhow::Result<Outcome>`.

pub(crate) mod fk;
pub(crate) mod ik;
pub(crate) mod jsonl;
