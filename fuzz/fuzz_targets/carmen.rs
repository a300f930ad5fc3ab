//! Fuzz target `carmen`: see `qftr_fuzz::carmen` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::carmen(data));
