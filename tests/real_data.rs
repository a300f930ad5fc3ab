//! End-to-end test of the detector on the real recording (sim-to-real).
