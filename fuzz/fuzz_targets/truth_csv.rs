//! Fuzz target `truth_csv`: see `qftr_fuzz::truth_csv` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::truth_csv(data));
