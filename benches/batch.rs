//! `screwgrasp batch` on 10 000 generated problems (4 contacts, mixed
//! models), with one thread and with two: the wall time of the whole
//! process, so that both cores' use is what is measured.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};

fn exe() -> PathBuf {
    // The benches run from the package root; the release binary is built
    // alongside them by `cargo bench`.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    target.join("release").join("screwgrasp")
}

fn bench(c: &mut Criterion) {
    let exe = exe();
    let build = Command::new(env!("CARGO"))
        .args(["build", "--release", "--bin", "screwgrasp"])
        .status();
    assert!(build.is_ok_and(|s| s.success()), "cannot build the binary");
    let dir = std::env::temp_dir().join("screwgrasp-batch-bench");
    let problems = dir.join("problems");
    if !problems.join("problem_009999.json").exists() {
        let ok = Command::new(&exe)
            .args([
                "generate",
                "--count",
                "10000",
                "--contacts",
                "4",
                "--models",
                "mixed",
                "--shape",
                "mixed",
            ])
            .arg(&problems)
            .status();
        assert!(ok.is_ok_and(|s| s.success()), "cannot generate problems");
    }
    let out = dir.join("solutions.jsonl");
    let mut g = c.benchmark_group("batch_10000");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    for jobs in ["1", "2"] {
        g.bench_function(format!("jobs_{jobs}"), |b| {
            b.iter(|| {
                let s = Command::new(&exe)
                    .arg("batch")
                    .arg(&problems)
                    .args(["--jobs", jobs, "--out"])
                    .arg(&out)
                    .stderr(std::process::Stdio::null())
                    .status();
                assert!(s.is_ok_and(|s| s.code() == Some(0) || s.code() == Some(1)));
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
