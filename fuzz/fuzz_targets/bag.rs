//! Fuzz target `bag`: see `qftr_fuzz::bag` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::bag(data));
