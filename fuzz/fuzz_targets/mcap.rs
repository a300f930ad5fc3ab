//! Fuzz target `mcap`: see `qftr_fuzz::mcap` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::mcap(data));
