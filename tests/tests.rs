//! End-to-end tests of the whole pipeline, one test binary with a module per area.

mod util;

mod learning;
mod real_data;
mod recordings;
mod render;
mod scenarios;
mod sweep;
