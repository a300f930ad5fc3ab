//! Fuzz target `scenario`: see `qftr_fuzz::scenario` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::scenario(data));
