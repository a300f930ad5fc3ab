//! What the membership figure (Fig. 4, 6; [`crate::plots::membership_png`]) draws: the six
//! labels of each learned rule as trapezoid corners, and the panels' domains over a data set.

use qftr_core::dataset::Dataset;
use qftr_core::fuzzy::Trapezoid;
use qftr_core::rule::Rule;

/// The six labels of one rule as trapezoids `<a, b, c, d>` (Fig. 4, 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuleLabels {
    /// `big_gap`, metres.
    pub big_gap: [f32; 4],
    /// `high_new`, on `P_new` in [0, 1].
    pub high_new: [f32; 4],
    /// `Q_s`, fraction of cells.
    pub q_s: [f32; 4],
    /// `S_t`, scans before now.
    pub s_t: [f32; 4],
    /// `Q_t`, fraction of instants.
    pub q_t: [f32; 4],
    /// `high_beams`, beams.
    pub high_beams: [f32; 4],
}

/// Domains of the panels: the largest gap and beams, and `T_BEFORE`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domains {
    /// Largest gap, metres.
    pub max_gap: f32,
    /// Largest beams.
    pub max_beams: f32,
    /// `T_BEFORE`.
    pub t_before: f32,
}

fn corners(t: &Trapezoid) -> [f32; 4] {
    [t.a(), t.b(), t.c(), t.d()]
}

/// The six labels of a rule, for [`crate::plots::membership_png`].
pub fn rule_labels(r: &Rule) -> RuleLabels {
    RuleLabels {
        big_gap: corners(&r.big_gap),
        high_new: corners(&r.qftp.high_new),
        q_s: corners(&r.qftp.q_s),
        s_t: corners(&r.qftp.s_t),
        q_t: corners(&r.qftp.q_t),
        high_beams: corners(&r.high_beams),
    }
}

/// The panels' domains for `data`: largest gap and beams, and `T_BEFORE`.
pub fn domains(data: &Dataset) -> Domains {
    let (mut g, mut b, mut t) = (0.0f32, 1.0f32, 1.0f32);
    for p in &data.patterns {
        g = g.max(p.pattern.gap);
        b = b.max(p.pattern.beams as f32);
        t = t.max(p.pattern.t_before as f32);
    }
    Domains {
        max_gap: g,
        max_beams: b,
        t_before: t,
    }
}
