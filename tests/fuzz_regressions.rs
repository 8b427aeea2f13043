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

/// Every input of the committed corpora (`tests/fuzz/corpus/`), replayed
/// the same way: the corpus is what a fuzzing run starts from, so a change
/// that breaks one of its inputs shows here, not only where cargo-fuzz is
/// installed (the corpus's own inputs once failed, unnoticed, after the
/// length scale changed).
#[test]
fn committed_corpora_replay_clean() {
    let corpus = |target: &str| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fuzz/corpus")
            .join(target)
    };
    let replay_all = |target: &str, run: fn(&[u8])| {
        let mut n = 0;
        for entry in std::fs::read_dir(corpus(target)).unwrap() {
            let path = entry.unwrap().path();
            let data = std::fs::read(&path).unwrap();
            let outcome = std::panic::catch_unwind(|| run(&data));
            assert!(outcome.is_ok(), "{target}: {} fails", path.display());
            n += 1;
        }
        n
    };
    assert!(replay_all("parse_solve", logic::parse_solve) >= 1000);
    assert!(replay_all("structured", logic::structured) >= 1000);
}
