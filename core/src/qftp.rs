//! Quantified fuzzy temporal propositions: Eq. (6) to (9) (issue 2).
