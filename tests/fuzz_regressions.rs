//! Every input the fuzzers ever found a fault with (`tests/fuzz/regressions/`),
//! replayed through the fuzz targets' own logic in an ordinary test build:
//! no panic, and every optimal or infeasible answer independently verified.

#[path = "fuzz/fuzz_targets/logic.rs"]
mod logic;

fn replay(target: &str, run: fn(&[u8])) -> usize {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz/regressions")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        eprintln!("replaying {}", path.display());
        run(&data);
        n += 1;
    }
    n
}

#[test]
fn parse_solve_regressions_pass() {
    assert!(replay("parse_solve", logic::parse_solve) >= 1);
}

#[test]
fn structured_regressions_pass() {
    assert!(replay("structured", logic::structured) >= 1);
}
