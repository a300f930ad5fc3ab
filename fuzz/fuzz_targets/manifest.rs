//! Fuzz target `manifest`: see `qftr_fuzz::manifest` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::manifest(data));
