//! Raw bytes through parsing, validation and solving (see `logic.rs`).
#![no_main]

#[path = "logic.rs"]
mod logic;

libfuzzer_sys::fuzz_target!(|data: &[u8]| logic::parse_solve(data));
