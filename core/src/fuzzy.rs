//! Trapezoidal fuzzy sets, linguistic labels, quantifiers and temporal references (issue 2).
