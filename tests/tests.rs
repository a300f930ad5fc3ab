//! End-to-end tests of the whole pipeline, one test binary with a module per area.

mod util;

mod exports;
mod fuzz_corpora;
mod gate_junit;
mod learning;
mod motion;
mod real_data;
mod realism;
mod recordings;
mod render;
mod scenarios;
mod sweep;
mod tracking;
