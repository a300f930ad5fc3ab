//! Fuzz target `ros_map`: see `qftr_fuzz::ros_map` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::ros_map(data));
