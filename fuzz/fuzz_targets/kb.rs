//! Fuzz target `kb`: see `qftr_fuzz::kb` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::kb(data));
