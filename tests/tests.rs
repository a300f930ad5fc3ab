//! End-to-end tests of the whole pipeline, one test binary with a module per area.

mod buildings;
mod calibrate;
mod cluster;
mod determinism;
mod disk_errors;
mod exports;
mod funnel_sim;
mod fuzz_corpora;
mod gate_junit;
mod kill;
mod learning;
mod legs;
mod many_scenes;
mod motion;
mod outputs;
mod real_data;
mod realism;
mod recordings;
mod render;
mod scenarios;
mod streaming;
mod sweep;
mod target;
mod tracking;
mod util;
