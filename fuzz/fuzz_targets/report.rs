//! Fuzz target `report`: see `qftr_fuzz::report` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::report(data));
