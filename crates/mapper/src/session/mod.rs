//! What the robots do outside the mission legs, so that a plan is a whole session a controller
//! plays from start to end: the transfers between legs ([`plan_transfer`]).

mod transfer;

pub use transfer::{
    check_transfer, plan_transfer, Route, Transfer, TransferError, TransferSettings,
    DEFAULT_ACCEL_RAD_S2, PARK,
};
