//! Fuzz target `truth_jsonl`: see `qftr_fuzz::truth_jsonl` for the input and the properties checked.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| qftr_fuzz::truth_jsonl(data));
