//! Arbitrary grasps into the allocator and the closed forms (see `logic.rs`).
#![no_main]

#[path = "logic.rs"]
mod logic;

libfuzzer_sys::fuzz_target!(|data: &[u8]| logic::structured(data));
