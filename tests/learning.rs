//! End-to-end tests of learning and the accuracy gates (issue 6).
