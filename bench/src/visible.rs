//! Which people a scan can see: a person is *visible* when at least one of their legs is hit by
//! at least [`MIN_LEG_BEAMS`] beams of the frame's lasers (together). Recall over visible people
//! beside recall over all people in range tells occlusion (legs no laser sees) apart from the
//! detector's own misses, as the DROW benchmark's visibility rule does for its annotations.

use qftr_sim::BeamLabel;
use std::collections::{BTreeMap, BTreeSet};

/// Beams a leg needs for its person to count as visible.
pub const MIN_LEG_BEAMS: usize = 3;

/// Ids of the people with a leg hit by at least [`MIN_LEG_BEAMS`] beams of `labels` (one list
/// of beam labels per laser of the frame).
pub fn visible_people(labels: &[Vec<BeamLabel>]) -> BTreeSet<u32> {
    let mut beams: BTreeMap<(u32, u8), usize> = BTreeMap::new();
    for scan in labels {
        for l in scan {
            if let BeamLabel::Leg { person, leg } = *l {
                *beams.entry((person, leg)).or_default() += 1;
            }
        }
    }
    beams
        .into_iter()
        .filter(|&(_, n)| n >= MIN_LEG_BEAMS)
        .map(|((person, _), _)| person)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leg_of_three_beams_makes_a_person_visible() {
        let leg = |person, leg| BeamLabel::Leg { person, leg };
        let labels = vec![
            // Laser 0: person 1's left leg twice, person 2's right leg three times.
            vec![
                leg(1, 0),
                leg(1, 0),
                BeamLabel::Wall,
                leg(2, 1),
                leg(2, 1),
                leg(2, 1),
            ],
            // Laser 1: person 1's left leg once more (3 in all); person 3's legs twice each.
            vec![
                leg(1, 0),
                leg(3, 0),
                leg(3, 0),
                leg(3, 1),
                leg(3, 1),
                BeamLabel::Nothing,
            ],
        ];
        let v: Vec<u32> = visible_people(&labels).into_iter().collect();
        // Person 3 has four beams, but two on each leg: not visible.
        assert_eq!(v, vec![1, 2]);
        assert!(visible_people(&[]).is_empty());
    }
}
