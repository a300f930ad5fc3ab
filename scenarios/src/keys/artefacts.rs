//! The scenario keys of the laser artefacts (`[artefacts]`), the odometry's calibration and
//! slip errors and the rig's blocked sectors (`qftr scenarios --keys`); the models are in
//! `qftr_sim::artefacts`, `qftr_sim::material` and the simulator's odometry errors.

use crate::keys::kind::{KeyDoc, KeyKind, f, k};

/// The artefact, odometry-error and blocked-sector keys, in `--keys` order.
pub fn keys() -> Vec<KeyDoc> {
    vec![
        k(
            "rig[].blocked_from_deg",
            KeyKind::OptFloat {
                min: -360.0,
                max: 360.0,
                min_open: false,
            },
            "start of a blocked sector of this laser's view (the robot's body), degrees in the laser's frame; its beams read invalid (0) with artefacts on",
        ),
        k(
            "rig[].blocked_to_deg",
            KeyKind::OptFloat {
                min: -360.0,
                max: 360.0,
                min_open: false,
            },
            "end of the blocked sector, degrees (with blocked_from_deg)",
        ),
        k(
            "rig[].no_echo_error_value",
            KeyKind::Bool,
            "this scanner reports a beam with no echo (open space beyond its reach, a surface that dropped out) as an error value (0) instead of its maximum range",
        ),
        k(
            "odometry.wheel_radius_error",
            f(-0.2, 0.2),
            "wheel-radius calibration error, a fraction: distance reads (1 + this) times the true one",
        ),
        k(
            "odometry.track_width_error",
            f(-0.2, 0.2),
            "track-width calibration error, a fraction: rotation reads 1 / (1 + this) times the true one",
        ),
        k(
            "odometry.slip_accel",
            f(0.0, 1.0),
            "wheel slip when accelerating: distance error sd per m/s of speed change, metres",
        ),
        k(
            "odometry.slip_turn",
            f(0.0, 1.0),
            "wheel slip when turning: rotation error sd as a fraction of the rotation",
        ),
        k(
            "artefacts.model",
            KeyKind::Enum(&["none", "physical"]),
            "the laser model: \"none\" (clean: every surface returns, constant noise, all beams at once) or \"physical\" (the keys below)",
        ),
        k(
            "artefacts.reach_scale",
            f(1e-3, 100.0),
            "multiplies every material's reach (range where half of square-on beams return: matte 30 m, dark 8, shiny 25, glass 6, cloth 20, dark cloth 7)",
        ),
        k(
            "artefacts.dropout_spread",
            f(0.01, 10.0),
            "spread (sd) of the log return signal: large values make returns flicker at any range",
        ),
        k(
            "artefacts.dropout_correlation",
            f(0.0, 1.0),
            "share of the return signal's variance held by the surface patch over scans (0: independent beams)",
        ),
        k(
            "artefacts.dropout_persist_s",
            f(1e-3, 1e4),
            "how long a surface patch keeps its return state, seconds",
        ),
        k(
            "artefacts.patch_m",
            f(0.01, 100.0),
            "side of a surface patch sharing one return state, metres",
        ),
        k(
            "artefacts.wall_section_m",
            f(0.01, 1000.0),
            "length of a wall section of one material, metres",
        ),
        k(
            "artefacts.wall_dark",
            f(0.0, 1.0),
            "share of wall sections that are dark",
        ),
        k(
            "artefacts.wall_shiny",
            f(0.0, 1.0),
            "share of wall sections that are shiny",
        ),
        k(
            "artefacts.wall_glass",
            f(0.0, 1.0),
            "share of wall sections that are glass (the rest is matte)",
        ),
        k(
            "artefacts.clutter_dark",
            f(0.0, 1.0),
            "share of clutter objects and wall features that are dark",
        ),
        k(
            "artefacts.clutter_shiny",
            f(0.0, 1.0),
            "share of clutter objects and wall features that are shiny (the rest is matte)",
        ),
        k(
            "artefacts.clothes_dark",
            f(0.0, 1.0),
            "share of people in dark trousers (the rest wear cloth of light or mid colours)",
        ),
        k(
            "artefacts.invalid_prob",
            f(0.0, 1.0),
            "chance of a random error reading (0) on any beam",
        ),
        k(
            "artefacts.mixed_pixel_prob",
            f(0.0, 1.0),
            "chance that a depth edge gives a mixed pixel (a range between foreground and background)",
        ),
        k(
            "artefacts.mixed_min_jump_m",
            f(0.0, 100.0),
            "smallest range jump between neighbouring beams that is a depth edge, metres",
        ),
        k(
            "artefacts.range_noise_per_m",
            f(0.0, 0.1),
            "range noise growth: sd = range_noise_sd_m + this * range, metres per metre",
        ),
        k(
            "artefacts.beam_divergence_deg",
            f(0.0, 10.0),
            "full divergence angle of a beam, degrees (legs grow by the half-footprint)",
        ),
        k(
            "artefacts.sweep_s",
            f(0.0, 1.0),
            "time a laser takes to sweep its field of view, seconds (each beam at its own time; 0: all at once)",
        ),
        k(
            "artefacts.unsynchronised",
            KeyKind::Bool,
            "whether each laser runs at its own phase (drawn from the seed) rather than in step",
        ),
        k(
            "artefacts.odometry_lag_s",
            f(0.0, 2.0),
            "laser-to-odometry time offset: the odometry handed out with a scan is that of this long before, seconds",
        ),
    ]
}
