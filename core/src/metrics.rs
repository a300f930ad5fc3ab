//! Table I figures and detection metrics (issue 6).
