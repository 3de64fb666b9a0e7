//! A mission the embedded facility reaches whole, for the tests of the validation and of the
//! leg solver that need every sample of a leg reachable.
//!
//! The embedded mission goes once round the target and crosses phase angles no lamp pose
//! hosts; these tests check the machinery, not the coverage, so they run on the scenario the
//! tool mapped whole until issue 12: the embedded mission steered to the morning side (phase
//! angle about 60–130°) at δ_L = 1/3000, with the lamp where it stood then ([`HAND_PLACED_LAMP`];
//! the embedded facility's lamp is now the pose `--lamp auto` chose for the embedded mission at
//! 1/2000). There both robots reach every leg. The fixture is that earlier state as it was, not
//! values chosen for these tests.

use std::sync::OnceLock;

use raffaello_mapper::facility::Facility;
use raffaello_mapper::leg::Leg;
use raffaello_mapper::mission::{itokawa, Mission};
use raffaello_mapper::preprocess::{legs, PreprocessSettings};

/// Waypoints on the morning side: {E} longitudes 15–60° with the Sun near 127°.
pub(crate) const MORNING_WAYPOINTS: [(f64, f64, f64); 5] = [
    (4200.0, 45.0, 10.0),
    (3000.0, 60.0, -18.0),
    (2700.0, 45.0, 12.0),
    (4500.0, 15.0, -8.0),
    (3500.0, 50.0, 12.0),
];

/// The length scale of the fixture.
pub(crate) const DELTA_L: f64 = 1.0 / 3000.0;

/// The embedded facility's lamp until issue 12, placed by hand: aperture at (1.475, −1.50,
/// 1.775) m, beaming due south (azimuth 90°) and 25° down; (position, azimuth, elevation).
pub(crate) const HAND_PLACED_LAMP: ([f64; 3], f64, f64) = ([1.475, -1.50, 1.775], 90.0, -25.0);

/// `f` with the lamp at [`HAND_PLACED_LAMP`] (its body and stand as they are).
pub(crate) fn with_hand_placed_lamp(mut f: Facility) -> Facility {
    let (position, azimuth, elevation) = HAND_PLACED_LAMP;
    f.lamp = f.lamp.with_pose(position, azimuth, elevation);
    f
}

/// The morning-side mission (built once).
pub(crate) fn morning_mission() -> &'static Mission {
    static M: OnceLock<Mission> = OnceLock::new();
    M.get_or_init(|| itokawa::with_waypoints(&MORNING_WAYPOINTS))
}

/// The embedded facility with the lamp at [`HAND_PLACED_LAMP`] and the mock-up at
/// [`DELTA_L`].
pub(crate) fn facility() -> Facility {
    let mut f = with_hand_placed_lamp(Facility::raffaello());
    f.mockup.delta_l = DELTA_L;
    f.validate()
        .expect("the embedded facility at 1/3000 with the hand-placed lamp");
    f
}

/// The pre-processing of the fixture: the defaults at [`DELTA_L`].
pub(crate) fn preprocess() -> PreprocessSettings {
    PreprocessSettings {
        length_scale: DELTA_L,
        ..PreprocessSettings::default()
    }
}

/// The facility and the 12 legs of the morning-side mission at [`DELTA_L`].
pub(crate) fn setup() -> (Facility, Vec<Leg>) {
    let l = legs(morning_mission(), &preprocess()).expect("the fixture pre-processes");
    (facility(), l)
}
