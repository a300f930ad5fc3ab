//! Laser artefacts: what a real scanner does that a clean ray cast does not.
//!
//! - **Intermittent returns** ([`crate::material`]): every surface has a material (walls in
//!   sections, each clutter object, each person's clothes); a beam's chance of no return
//!   rises with range and incidence and depends on the material, and it is correlated over
//!   scans: each surface patch keeps a reflectance state for `dropout_persist_s`, so a dark
//!   wall stays faint for a few scans and then flickers back.
//! - **Invalid readings**: a hit nearer than the laser's minimum range, a beam inside a
//!   blocked sector of the field of view (the robot's own body), and rare random error
//!   readings read 0 (below `range_min`: ROS REP 117's invalid reading).
//! - **Mixed pixels**: at a depth edge the footprint of a beam straddles the foreground and
//!   the background, and the scanner reports a range between the two (Ye & Borenstein 2002;
//!   Tang et al., *Comparative analysis of depth-discontinuity and mixed-pixel detection
//!   algorithms*, 2007).
//! - **Range noise growing with range** (`range_noise_sd_m + range_noise_per_m * r`) and
//!   **beam width** (a diverging beam of `beam_divergence_deg` hits a leg its centre line
//!   would graze: legs grow by the beam's half-footprint at their range).
//! - **Timing**: each beam is taken at its own time within the sweep (motion distortion while
//!   turning: a first-order correction of the beam's bearing and origin with the laser's
//!   velocity), lasers that are not synchronised with each other, and a laser-to-odometry
//!   time offset (the odometry handed out with a scan is that of `odometry_lag_s` earlier).
//!
//! Everything random comes from one stream of the run's seed (draws in a fixed number per
//! beam) and from a hash of the run's seed, the patch and the time slot (the patch states), so
//! the other streams draw what they drew without artefacts.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::frame::BeamLabel;
use crate::material::{self, Material};

/// Which laser model the simulator uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ArtefactModel {
    /// Today's clean laser: every surface returns, Gaussian noise of constant spread, all
    /// beams at one instant, lasers synchronised, odometry on time.
    #[default]
    None,
    /// Every artefact of `[artefacts]`, with its keys.
    Physical,
}

/// `[artefacts]`: the laser's imperfections (used when `model = "physical"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArtefactsConfig {
    /// `none` (clean laser) or `physical`.
    pub model: ArtefactModel,
    /// Multiplies every material's reach (the range at which half of square-on beams return).
    pub reach_scale: f64,
    /// Spread of the log return signal (`sigma` of [`crate::material`]): small values make
    /// the range at which returns stop sharp, large ones make returns flicker at any range.
    pub dropout_spread: f64,
    /// Share of the signal's variance that belongs to the surface patch and persists over
    /// scans (0: independent per beam, 1: a patch either returns or not for a while).
    pub dropout_correlation: f64,
    /// How long a patch keeps its reflectance state, seconds.
    pub dropout_persist_s: f64,
    /// Side of a surface patch that shares one state, metres.
    pub patch_m: f64,
    /// Length of a wall section that has one material, metres.
    pub wall_section_m: f64,
    /// Share of wall sections that are dark.
    pub wall_dark: f64,
    /// Share of wall sections that are shiny.
    pub wall_shiny: f64,
    /// Share of wall sections that are glass.
    pub wall_glass: f64,
    /// Share of clutter and wall features that are dark.
    pub clutter_dark: f64,
    /// Share of clutter and wall features that are shiny.
    pub clutter_shiny: f64,
    /// Share of people in dark trousers.
    pub clothes_dark: f64,
    /// Chance of a random error reading (0) on any beam.
    pub invalid_prob: f64,
    /// Chance that a depth edge gives a mixed pixel.
    pub mixed_pixel_prob: f64,
    /// Smallest range jump between neighbouring beams that is a depth edge, metres.
    pub mixed_min_jump_m: f64,
    /// Range noise growth: the spread is `range_noise_sd_m + this * range`, metres per metre.
    pub range_noise_per_m: f64,
    /// Full divergence angle of a beam, degrees.
    pub beam_divergence_deg: f64,
    /// Time the laser takes to sweep its field of view, seconds (0: all beams at once).
    pub sweep_s: f64,
    /// Whether each laser starts its schedule at its own phase (drawn from the seed).
    pub unsynchronised: bool,
    /// The odometry handed out with a scan is that of this long before the scan, seconds.
    pub odometry_lag_s: f64,
}

impl Default for ArtefactsConfig {
    fn default() -> Self {
        Self {
            model: ArtefactModel::None,
            reach_scale: 1.0,
            dropout_spread: 0.8,
            dropout_correlation: 0.7,
            dropout_persist_s: 0.4,
            patch_m: 0.3,
            wall_section_m: 2.0,
            wall_dark: 0.15,
            wall_shiny: 0.1,
            wall_glass: 0.05,
            clutter_dark: 0.3,
            clutter_shiny: 0.2,
            clothes_dark: 0.4,
            invalid_prob: 0.002,
            mixed_pixel_prob: 0.3,
            mixed_min_jump_m: 0.15,
            range_noise_per_m: 0.002,
            beam_divergence_deg: 0.25,
            sweep_s: 0.025,
            unsynchronised: true,
            odometry_lag_s: 0.0,
        }
    }
}

impl ArtefactsConfig {
    /// Whether the physical model is on.
    pub fn on(&self) -> bool {
        self.model == ArtefactModel::Physical
    }

    /// Checks every value; the error names the key at fault.
    pub fn check(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, v: f64, lo: f64, hi: f64| -> Result<(), (String, String)> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err((
                    format!("artefacts.{k}"),
                    format!("must be in [{lo}, {hi}], got {v}"),
                ))
            }
        };
        bad("reach_scale", self.reach_scale, 1e-3, 100.0)?;
        bad("dropout_spread", self.dropout_spread, 0.01, 10.0)?;
        bad("dropout_correlation", self.dropout_correlation, 0.0, 1.0)?;
        bad("dropout_persist_s", self.dropout_persist_s, 1e-3, 1e4)?;
        bad("patch_m", self.patch_m, 0.01, 100.0)?;
        bad("wall_section_m", self.wall_section_m, 0.01, 1000.0)?;
        for (k, v) in [
            ("wall_dark", self.wall_dark),
            ("wall_shiny", self.wall_shiny),
            ("wall_glass", self.wall_glass),
            ("clutter_dark", self.clutter_dark),
            ("clutter_shiny", self.clutter_shiny),
            ("clothes_dark", self.clothes_dark),
            ("invalid_prob", self.invalid_prob),
            ("mixed_pixel_prob", self.mixed_pixel_prob),
        ] {
            bad(k, v, 0.0, 1.0)?;
        }
        if self.wall_dark + self.wall_shiny + self.wall_glass > 1.0 + 1e-9 {
            return Err((
                "artefacts.wall_dark".into(),
                "wall_dark + wall_shiny + wall_glass must be at most 1".into(),
            ));
        }
        if self.clutter_dark + self.clutter_shiny > 1.0 + 1e-9 {
            return Err((
                "artefacts.clutter_dark".into(),
                "clutter_dark + clutter_shiny must be at most 1".into(),
            ));
        }
        bad("mixed_min_jump_m", self.mixed_min_jump_m, 0.0, 100.0)?;
        bad("range_noise_per_m", self.range_noise_per_m, 0.0, 0.1)?;
        bad("beam_divergence_deg", self.beam_divergence_deg, 0.0, 10.0)?;
        bad("sweep_s", self.sweep_s, 0.0, 1.0)?;
        bad("odometry_lag_s", self.odometry_lag_s, 0.0, 2.0)?;
        Ok(())
    }

    /// The material of the surface a beam hit at world point `p` (`None` for no hit).
    pub fn material(&self, key: u64, label: BeamLabel, p: [f64; 2]) -> Option<Material> {
        match label {
            BeamLabel::Nothing => None,
            BeamLabel::Wall => {
                let (a, b) = surface_cell(p, self.wall_section_m);
                let u = unit(hash(key, 1, a, b));
                Some(material::pick(
                    u,
                    Material::Matte,
                    &[
                        (Material::Dark, self.wall_dark),
                        (Material::Shiny, self.wall_shiny),
                        (Material::Glass, self.wall_glass),
                    ],
                ))
            }
            BeamLabel::Static(id) => {
                let u = unit(hash(key, 2, i64::from(id), 0));
                Some(material::pick(
                    u,
                    Material::Matte,
                    &[
                        (Material::Dark, self.clutter_dark),
                        (Material::Shiny, self.clutter_shiny),
                    ],
                ))
            }
            BeamLabel::Leg { person, .. } => {
                let u = unit(hash(key, 3, i64::from(person), 0));
                Some(material::pick(
                    u,
                    Material::Cloth,
                    &[(Material::DarkCloth, self.clothes_dark)],
                ))
            }
        }
    }

    /// The persistent standard-normal state of the patch a beam hit at `p`, at time `t`:
    /// constant over a slot of `dropout_persist_s` (each patch with its own phase), fresh
    /// in the next.
    pub fn patch_state(&self, key: u64, label: BeamLabel, p: [f64; 2], t: f64) -> f64 {
        self.cell_state(key, self.patch_of(label, p), t)
    }

    /// The patch a beam with `label` hit at `p` lies on (what [`Self::patch_state`] keys on):
    /// beams on one patch share its state.
    pub fn patch_of(&self, label: BeamLabel, p: [f64; 2]) -> (i64, i64) {
        match label {
            BeamLabel::Leg { person, leg } => (i64::from(person) * 2 + i64::from(leg), -1),
            BeamLabel::Static(id) => {
                let (a, b) = surface_cell(p, self.patch_m);
                (i64::from(id) << 20 ^ a, b)
            }
            _ => surface_cell(p, self.patch_m),
        }
    }

    /// [`Self::patch_state`] of patch `(a, b)` (from [`Self::patch_of`]) at time `t`.
    pub fn cell_state(&self, key: u64, (a, b): (i64, i64), t: f64) -> f64 {
        let phase = unit(hash(key, 4, a, b));
        let slot = (t / self.dropout_persist_s + phase).floor() as i64;
        normal(hash(key ^ slot as u64, 5, a, b), hash(key, 6 + slot, a, b))
    }
}

/// Turn of the grid that cuts surfaces into patches and sections, radians. Walls of halls
/// and of ROS maps run along the axes, often on a multiple of the cell side; on an axis-aligned
/// grid such a wall lies on a cell border, and the rounding of its hit points flips it from
/// one cell to the other beam by beam (a speckle of single-beam dropouts no real scanner
/// shows). Turned, the grid crosses every such wall at an angle.
const SURFACE_GRID_TURN: f64 = 0.37;

/// The cell of side `side` holding world point `p`, on a grid turned by
/// [`SURFACE_GRID_TURN`] and offset by half a cell: the patch or wall section `p` lies on.
pub fn surface_cell(p: [f64; 2], side: f64) -> (i64, i64) {
    let (sin, cos) = SURFACE_GRID_TURN.sin_cos();
    let u = cos * p[0] + sin * p[1];
    let v = -sin * p[0] + cos * p[1];
    (
        (u / side + 0.5).floor() as i64,
        (v / side + 0.5).floor() as i64,
    )
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A hash of the run's key, a domain tag and two integer coordinates.
pub fn hash(key: u64, tag: i64, a: i64, b: i64) -> u64 {
    let h = mix(key ^ (tag as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let h = mix(h ^ (a as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f));
    mix(h ^ (b as u64).wrapping_mul(0x1656_67b1_9e37_79f9))
}

/// A hash as a uniform number in `[0, 1)`.
pub fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A standard normal number from two hashes (Box-Muller).
pub fn normal(h1: u64, h2: u64) -> f64 {
    let u1 = unit(h1).max(1e-300);
    let u2 = unit(h2);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The per-beam random draws of one scan, a fixed number per beam.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BeamDraws {
    /// The beam's own part of the return signal (standard normal).
    pub(crate) g: f64,
    /// Uniform: random error reading.
    pub(crate) invalid: f64,
    /// Uniform: whether an edge at this beam gives a mixed pixel.
    pub(crate) mixed: f64,
    /// Uniform: where between foreground and background the mixed pixel lies.
    pub(crate) mix_at: f64,
}

impl BeamDraws {
    pub(crate) fn draw(rng: &mut ChaCha8Rng) -> Self {
        BeamDraws {
            g: rng.sample(StandardNormal),
            invalid: rng.random::<f64>(),
            mixed: rng.random::<f64>(),
            mix_at: rng.random::<f64>(),
        }
    }
}

/// Incidence cosine of beam `i` from the hit points of its neighbours on the same surface
/// (`points[i]` is `None` for no hit): `|cos|` of the angle between the beam and the normal
/// of the local surface line; 1 (square on) when no neighbour hit the same surface.
pub(crate) fn incidence_cos(
    points: &[Option<([f64; 2], BeamLabel)>],
    i: usize,
    dir: [f64; 2],
) -> f64 {
    let Some((p, label)) = points[i] else {
        return 1.0;
    };
    let near = |j: usize| -> Option<[f64; 2]> {
        let (q, l) = points.get(j).copied().flatten()?;
        let d = [q[0] - p[0], q[1] - p[1]];
        (l == label && d[0] * d[0] + d[1] * d[1] < 0.09).then_some(q)
    };
    let before = if i > 0 { near(i - 1) } else { None };
    let after = near(i + 1);
    let (a, b) = match (before, after) {
        (Some(a), Some(b)) => (a, b),
        (Some(a), None) => (a, p),
        (None, Some(b)) => (p, b),
        (None, None) => return 1.0,
    };
    let t = [b[0] - a[0], b[1] - a[1]];
    let n = (t[0] * t[0] + t[1] * t[1]).sqrt();
    if n < 1e-9 {
        return 1.0;
    }
    // The normal is perpendicular to the tangent t.
    ((-t[1] * dir[0] + t[0] * dir[1]) / n).abs()
}

/// A mixed pixel at the edge between a foreground range `near` and a background range
/// `far`: the range a fraction `at` of the way from one to the other.
pub fn mixed_range(near: f64, far: f64, at: f64) -> f64 {
    near + at.clamp(0.0, 1.0) * (far - near)
}

/// Range noise spread at range `r`: `sd + per_m * r`, metres.
pub fn noise_sd(sd: f64, per_m: f64, r: f64) -> f64 {
    sd + per_m * r
}

/// A leg's radius as a diverging beam of full angle `divergence` (radians) sees it from
/// `distance`: the radius plus the beam's half-footprint there.
pub fn widened_radius(radius: f64, distance: f64, divergence: f64) -> f64 {
    radius + distance * (divergence / 2.0).tan()
}

/// Whether a laser bearing `a` (radians, laser frame) lies in the blocked sector `[lo, hi]`
/// (radians, `lo <= hi`).
pub fn blocked(a: f64, sector: Option<(f64, f64)>) -> bool {
    sector.is_some_and(|(lo, hi)| a >= lo && a <= hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hand_computed_models() {
        assert!((mixed_range(1.0, 3.0, 0.25) - 1.5).abs() < 1e-12);
        assert!((noise_sd(0.01, 0.002, 5.0) - 0.02).abs() < 1e-12);
        // 1 degree of divergence at 4 m: 4 * tan(0.5 deg) = 4 * 0.0087269 = 0.0349075 m.
        let w = widened_radius(0.06, 4.0, 1.0f64.to_radians());
        assert!((w - 0.06 - 0.034_907_5).abs() < 1e-6, "{w}");
        assert!(blocked(0.5, Some((0.4, 0.6))));
        assert!(!blocked(0.7, Some((0.4, 0.6))));
        assert!(!blocked(0.5, None));
    }

    #[test]
    fn incidence_of_a_wall_seen_at_45_degrees() {
        // A wall along y = x - 1 hit by a beam along +x: the normal (1, -1)/sqrt 2 makes 45
        // degrees with the beam.
        let pts: Vec<_> = [0.0, 0.05, 0.1]
            .iter()
            .map(|y| Some(([1.0 + y, *y], BeamLabel::Wall)))
            .collect();
        let c = incidence_cos(&pts, 1, [1.0, 0.0]);
        assert!((c - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12, "{c}");
        // Square on: a wall along x = 2.
        let pts: Vec<_> = [-0.05, 0.0, 0.05]
            .iter()
            .map(|y| Some(([2.0, *y], BeamLabel::Wall)))
            .collect();
        assert!((incidence_cos(&pts, 1, [1.0, 0.0]) - 1.0).abs() < 1e-12);
        // No neighbour on the same surface: taken square on.
        let pts = vec![None, Some(([2.0, 0.0], BeamLabel::Wall)), None];
        assert_eq!(incidence_cos(&pts, 1, [1.0, 0.0]), 1.0);
    }

    #[test]
    fn a_wall_on_an_axis_is_not_split_beam_by_beam() {
        // A wall along y = 0 and one along x = 3, sampled every centimetre, each point once a
        // hair to either side (the rounding of a hit point): both sides lie in the same cell,
        // and the cell changes only where the turned grid crosses the wall.
        for side in [0.5, 1.0, 2.0] {
            for wall in [|t: f64, e: f64| [t, e], |t: f64, e: f64| [3.0 + e, t]] {
                let cells: Vec<(i64, i64)> = (0..1000)
                    .map(|i| {
                        let t = i as f64 * 0.01;
                        let c = surface_cell(wall(t, 1e-12), side);
                        assert_eq!(c, surface_cell(wall(t, -1e-12), side), "{t} {side}");
                        c
                    })
                    .collect();
                let changes = cells.windows(2).filter(|w| w[0] != w[1]).count();
                let (sin, cos) = SURFACE_GRID_TURN.sin_cos();
                let most = (10.0 * (sin + cos) / side).ceil() as usize + 1;
                assert!(changes >= 1 && changes <= most, "{changes} > {most}");
            }
        }
    }

    #[test]
    fn patch_states_persist_within_a_slot_and_change_between() {
        let cfg = ArtefactsConfig {
            dropout_persist_s: 0.5,
            ..ArtefactsConfig::default()
        };
        let p = [3.1, 4.2];
        let states: Vec<f64> = (0..200)
            .map(|k| cfg.patch_state(7, BeamLabel::Wall, p, k as f64 * 0.1))
            .collect();
        // Slots of 0.5 s at 0.1 s steps: at most one change in any 5 consecutive samples.
        let changes = states.windows(2).filter(|w| w[0] != w[1]).count();
        assert!((35..=41).contains(&changes), "{changes} changes in 20 s");
        // The same patch, time and key: the same state; another key: another state.
        assert_eq!(
            cfg.patch_state(7, BeamLabel::Wall, p, 1.0),
            cfg.patch_state(7, BeamLabel::Wall, p, 1.0)
        );
        assert_ne!(
            cfg.patch_state(7, BeamLabel::Wall, p, 1.0),
            cfg.patch_state(8, BeamLabel::Wall, p, 1.0)
        );
        // The states are standard normal: mean near 0, variance near 1 over many patches.
        let v: Vec<f64> = (0..4000)
            .map(|i| cfg.patch_state(1, BeamLabel::Wall, [i as f64 * 0.31, 0.0], 0.0))
            .collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.06 && (var - 1.0).abs() < 0.08,
            "{mean} {var}"
        );
    }

    #[test]
    fn materials_follow_their_shares() {
        let cfg = ArtefactsConfig {
            clothes_dark: 0.4,
            ..ArtefactsConfig::default()
        };
        let dark = (0..2000)
            .filter(|&p| {
                cfg.material(3, BeamLabel::Leg { person: p, leg: 0 }, [0.0, 0.0])
                    == Some(Material::DarkCloth)
            })
            .count();
        assert!((700..=900).contains(&dark), "{dark} of 2000");
        // Both legs of a person wear the same trousers.
        for p in 0..50 {
            assert_eq!(
                cfg.material(3, BeamLabel::Leg { person: p, leg: 0 }, [0.0, 0.0]),
                cfg.material(3, BeamLabel::Leg { person: p, leg: 1 }, [5.0, 1.0])
            );
        }
        assert_eq!(cfg.material(3, BeamLabel::Nothing, [0.0, 0.0]), None);
    }

    #[test]
    fn the_defaults_check_and_bad_values_name_their_key() {
        assert!(ArtefactsConfig::default().check().is_ok());
        let bad = ArtefactsConfig {
            wall_dark: 0.6,
            wall_shiny: 0.6,
            ..ArtefactsConfig::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "artefacts.wall_dark");
        let bad = ArtefactsConfig {
            sweep_s: -1.0,
            ..ArtefactsConfig::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "artefacts.sweep_s");
    }

    proptest! {
        #[test]
        fn mixed_pixels_lie_between(near in 0.0f64..10.0, far in 0.0f64..10.0, at in -1.0f64..2.0) {
            let r = mixed_range(near, far, at);
            prop_assert!(r >= near.min(far) - 1e-12 && r <= near.max(far) + 1e-12);
        }
    }
}
