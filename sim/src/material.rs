//! Surface materials and the chance that a laser beam gets no return from them.
//!
//! A time-of-flight scanner (Hokuyo UTM, SICK LMS) reports a range when the returned pulse
//! is strong enough. The return falls with the square of the range, with the surface's
//! reflectance, and with the incidence angle: as `cos(a)` for a matte (Lambertian) surface,
//! much faster for shiny and glass surfaces, which reflect the pulse away unless it hits them
//! nearly square on (the LIDAR equation, e.g. Kneip et al., *Characterization of the compact
//! Hokuyo URG-04LX 2D laser range scan sensor*, 2009; Ye & Borenstein, *Characterization of a
//! 2-D laser scanner for mobile robot obstacle negotiation*, ICRA 2002).
//!
//! Here the log of the returned signal is Gaussian around its mean with spread `sigma` (the
//! patch's own reflectance varies, dust, texture); a beam returns when
//!
//! `ln(signal) = ln(rho) + k ln(cos a) - 2 ln(r) + sigma g >= ln(threshold)`,  `g ~ N(0, 1)`,
//!
//! which, with `reach` the range at which a square-on beam returns half the time, reads
//! "no return iff `g < 2 ln(r / R) / sigma`" with `R = reach * cos(a)^(k/2)`, so
//!
//! `P(no return) = Phi(2 ln(r / R) / sigma)`.
//!
//! `g` mixes a per-patch part that persists over a few scans (a dark wall stays faint) with a
//! per-beam part: [`no_return`] takes it as an argument; [`crate::artefacts`] draws it.

use serde::{Deserialize, Serialize};

/// What a surface is made of (or, for people, what they wear).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Material {
    /// Painted plaster, wood, concrete: diffuse, bright.
    Matte,
    /// Dark paint, black plastic, rubber: diffuse, little light back.
    Dark,
    /// Polished metal, gloss paint, lacquered wood: bright square on, faint at a glance.
    Shiny,
    /// Glass doors and panels: a return only nearly square on.
    Glass,
    /// Trousers and skirts of light or mid colours.
    Cloth,
    /// Dark trousers (jeans, black cloth).
    DarkCloth,
}

/// Every material, in a fixed order.
pub const MATERIALS: [Material; 6] = [
    Material::Matte,
    Material::Dark,
    Material::Shiny,
    Material::Glass,
    Material::Cloth,
    Material::DarkCloth,
];

impl Material {
    /// Range at which a square-on beam returns half the time, metres (before the scenario's
    /// `artefacts.reach_scale`). Values in the spirit of the datasheets' "range on 10 %
    /// reflectance" (a Hokuyo UTM-30LX: 30 m on white, about 10 m on dark surfaces).
    pub fn reach_m(self) -> f64 {
        match self {
            Material::Matte => 30.0,
            Material::Dark => 8.0,
            Material::Shiny => 25.0,
            Material::Glass => 6.0,
            Material::Cloth => 20.0,
            Material::DarkCloth => 7.0,
        }
    }

    /// Exponent `k` of `cos(a)^k` in the returned signal: 1 for a diffuse surface, larger for
    /// a specular one.
    pub fn incidence_exponent(self) -> f64 {
        match self {
            Material::Matte | Material::Dark | Material::Cloth | Material::DarkCloth => 1.0,
            Material::Shiny => 6.0,
            Material::Glass => 16.0,
        }
    }
}

/// The standard normal cumulative distribution `Phi(x)` (Abramowitz & Stegun 7.1.26 for
/// `erf`, absolute error below 1.5e-7).
pub fn std_normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The effective reach `R = reach * cos(a)^(k/2)` of a beam hitting `material` with
/// incidence cosine `cos_a` (clamped to `[1e-3, 1]`), metres.
pub fn effective_reach(material: Material, reach_scale: f64, cos_a: f64) -> f64 {
    let c = cos_a.clamp(1e-3, 1.0);
    reach_scale * material.reach_m() * c.powf(material.incidence_exponent() / 2.0)
}

/// The no-return threshold on `g`: a beam at range `r` gets no return iff `g` is below it
/// (`2 ln(r / R) / sigma`, see the module doc).
pub fn no_return_threshold(range: f64, reach: f64, sigma: f64) -> f64 {
    2.0 * (range.max(1e-6) / reach.max(1e-9)).ln() / sigma.max(1e-9)
}

/// `P(no return)` of a beam at range `r` with effective reach `reach` and spread `sigma`.
pub fn no_return_probability(range: f64, reach: f64, sigma: f64) -> f64 {
    std_normal_cdf(no_return_threshold(range, reach, sigma))
}

/// Whether a beam with standard-normal draw `g` gets no return.
pub fn no_return(range: f64, reach: f64, sigma: f64, g: f64) -> bool {
    g < no_return_threshold(range, reach, sigma)
}

/// A material drawn from a mixture: `dark`, `shiny`, `glass` are the shares of those
/// materials, the rest is `base`; `u` is uniform in `[0, 1)`.
pub fn pick(u: f64, base: Material, shares: &[(Material, f64)]) -> Material {
    let mut acc = 0.0;
    for &(m, p) in shares {
        acc += p;
        if u < acc {
            return m;
        }
    }
    base
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn phi_matches_tabulated_values() {
        // Tables of the standard normal: Phi(0) = 0.5, Phi(1) = 0.841345, Phi(-1.96) = 0.024998.
        assert!((std_normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((std_normal_cdf(1.0) - 0.841_344_7).abs() < 2e-7);
        assert!((std_normal_cdf(-1.96) - 0.024_997_9).abs() < 2e-7);
        assert!((std_normal_cdf(3.0) - 0.998_650_1).abs() < 2e-7);
    }

    #[test]
    fn half_the_beams_return_at_the_reach() {
        // Square on, a matte wall at reach_scale 0.2: R = 0.2 * 30 = 6 m.
        let r = effective_reach(Material::Matte, 0.2, 1.0);
        assert!((r - 6.0).abs() < 1e-12);
        assert!((no_return_probability(6.0, r, 0.5) - 0.5).abs() < 1e-7);
        // At 3 m: threshold 2 ln(0.5) / 0.5 = -2.7726, Phi = 0.00278.
        let p = no_return_probability(3.0, r, 0.5);
        assert!((p - 0.002_781).abs() < 2e-5, "{p}");
    }

    #[test]
    fn glass_returns_only_square_on() {
        // Glass, 60 degrees off square: R = 6 * 0.5^8 = 0.0234 m: nothing comes back at 2 m.
        let r = effective_reach(Material::Glass, 1.0, 0.5);
        assert!((r - 6.0 * 0.5f64.powi(8)).abs() < 1e-12);
        assert!(no_return_probability(2.0, r, 0.5) > 0.999_999);
        // Square on at 2 m it mostly returns: threshold 2 ln(2/6)/0.5 = -4.39.
        let r0 = effective_reach(Material::Glass, 1.0, 1.0);
        assert!(no_return_probability(2.0, r0, 0.5) < 1e-4);
    }

    #[test]
    fn mixture_picks_by_share() {
        let shares = [(Material::Dark, 0.2), (Material::Glass, 0.1)];
        assert_eq!(pick(0.1, Material::Matte, &shares), Material::Dark);
        assert_eq!(pick(0.25, Material::Matte, &shares), Material::Glass);
        assert_eq!(pick(0.35, Material::Matte, &shares), Material::Matte);
    }

    proptest! {
        /// Farther and more oblique never returns more often.
        #[test]
        fn no_return_rises_with_range_and_incidence(
            r in 0.05f64..30.0, dr in 0.0f64..5.0, c in 0.01f64..1.0, dc in 0.0f64..0.5,
            m in 0usize..6, sigma in 0.1f64..2.0,
        ) {
            let m = MATERIALS[m];
            let near = no_return_probability(r, effective_reach(m, 1.0, c), sigma);
            let far = no_return_probability(r + dr, effective_reach(m, 1.0, c), sigma);
            prop_assert!(far >= near - 1e-12);
            let square = no_return_probability(r, effective_reach(m, 1.0, (c + dc).min(1.0)), sigma);
            prop_assert!(square <= near + 1e-12);
            prop_assert!((0.0..=1.0).contains(&near));
        }

        /// The decision with a draw agrees with the probability: P(g < threshold) = Phi.
        #[test]
        fn decision_and_probability_agree(r in 0.1f64..20.0, reach in 0.5f64..30.0, g in -4.0f64..4.0) {
            let p = no_return_probability(r, reach, 0.7);
            prop_assert_eq!(no_return(r, reach, 0.7, g), std_normal_cdf(g) < p);
        }
    }
}
