//! The real binary, run in temporary directories: every command, whole
//! outputs against expected files compared by structure and value (numbers
//! to 1e-6 relative; timings, iteration counts and the non-unique escape
//! twist masked, the twist checked as a certificate instead), exit codes, a
//! table of broken inputs, and a closed pipe.
//!
//! `SCREWGRASP_BLESS=1 cargo test --release --test cli` rewrites the
//! expected files in `tests/golden/` (masked) after a deliberate change of
//! output; review the diff before committing it.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use assert_cmd::cargo::CommandCargoExt;
use common::golden::{compare_json, compare_text, line_matches, mask, mask_json};
use screwgrasp::{Problem, Twist, Vector3};

fn bin() -> Command {
    let mut c = Command::cargo_bin("screwgrasp").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Run {
    let out = bin().args(args).output().unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

/// `report --repeat 1` on the problems of `dir` (into `dir/report`): its
/// `report.md`.
fn report_md(dir: &Path) -> String {
    let out = dir.join("report");
    let (problems, out) = (dir.display().to_string(), out.display().to_string());
    let r = run(&[
        "report",
        "--problems",
        &problems,
        "--out",
        &out,
        "--repeat",
        "1",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    std::fs::read_to_string(Path::new(&out).join("report.md")).unwrap()
}

/// The bundled tripod as JSON, for tests that write variants of it.
fn bundled_tripod() -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/tripod_sphere.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn golden_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Compares `actual` (masked) with the expected file by structure and value.
#[track_caller]
fn golden(name: &str, actual: &str) {
    let path = golden_path(name);
    let actual = mask(actual);
    if std::env::var_os("SCREWGRASP_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|_| panic!("no expected file {}", path.display()));
    if let Err(diff) = compare_text(&expected, &actual) {
        panic!("{name} differs from {}:\n{diff}", path.display());
    }
}

/// The JSON keys not judged as values: timings and solver effort, the
/// rounding-level residual, and the non-unique escape twist.
const VOLATILE: [&str; 5] = [
    "solver.iterations",
    "solver.solve_time_s",
    "solver.attempts",
    "residual",
    "escape_twist",
];

/// Compares JSON output with the expected file by structure and value.
#[track_caller]
fn golden_json(name: &str, actual: &str) {
    let path = golden_path(name);
    let mut actual: serde_json::Value = serde_json::from_str(actual).unwrap();
    mask_json(&mut actual, &VOLATILE);
    if std::env::var_os("SCREWGRASP_BLESS").is_some() {
        let text = serde_json::to_string_pretty(&actual).unwrap() + "\n";
        std::fs::write(&path, text).unwrap();
        return;
    }
    let expected: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .unwrap_or_else(|_| panic!("no expected file {}", path.display())),
    )
    .unwrap();
    if let Err(diff) = compare_json(&expected, &actual) {
        panic!("{name} differs from {}:\n{diff}", path.display());
    }
}

/// The escape twist of a solution's JSON, checked as a certificate of its
/// problem by the tests' independent checker.
#[track_caller]
fn assert_certificate(file: &str, solution: &serde_json::Value) {
    let p = Problem::from_file(Path::new(file)).unwrap();
    let v = |k: &str| {
        let a = solution["escape_twist"][k].as_array().unwrap();
        Vector3::new(
            a[0].as_f64().unwrap(),
            a[1].as_f64().unwrap(),
            a[2].as_f64().unwrap(),
        )
    };
    let twist = Twist::new(v("angular"), v("linear"));
    assert!(
        common::certificate_holds(&p.grasp, &p.external, p.task.friction_margin, &twist),
        "{file}: the printed escape twist is no certificate"
    );
}

#[test]
fn the_comparison_judges_values_and_shows_every_difference() {
    assert!(line_matches("  total   11.490 N", "  total   11.4900 N"));
    assert!(!line_matches("  total   11.490 N", "  total   11.491 N"));
    assert!(line_matches(
        "f̂_1 = 7.9991 + ε 0.0011995",
        "f̂_1 = 7.9991 + ε 0.0011995"
    ));
    assert!(!line_matches("f̂_1 = 7.9991", "f̂_2 = 7.9991"));
    assert!(line_matches("time [..] µs", "time 56.7 µs"));
    assert!(line_matches("a [..] b [..]", "a 1 b 2 3"));
    assert!(!line_matches("a [..] b", "a 1 c"));
    assert!(compare_text("x 1\n...\ny 2\n", "x 1\nq\nr\ny 2\n").is_ok());
    // Every differing line is shown, and lines only one side has; an
    // inserted line shows as one difference, not as a cascade.
    let diff = compare_text("x 1\ny 2\nw\n", "x 1\ny 3\nw\nextra\n").unwrap_err();
    assert_eq!(diff.lines().count(), 3, "{diff}");
    let diff = compare_text("a\nb\nc\nd\n", "a\nnew\nb\nc\nd\n").unwrap_err();
    assert_eq!(diff, "+ actual line 2:   new");
    let diff = compare_json(
        &serde_json::json!({"a": [1.0, 2.0], "b": "x", "t": "[..]"}),
        &serde_json::json!({"a": [1.0, 2.1], "b": "y", "t": 5, "c": 1}),
    )
    .unwrap_err();
    assert_eq!(diff.lines().count(), 3, "{diff}");
}

#[test]
fn solve_prints_a_table_and_json() {
    let r = run(&["solve", "problems/tripod_sphere.json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.is_empty());
    golden("solve_tripod_sphere.txt", &r.stdout);
    let r = run(&["solve", "problems/tripod_sphere.json", "--json"]);
    assert_eq!(r.code, 0);
    golden_json("solve_tripod_sphere.json", &r.stdout);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    for key in [
        "name",
        "status",
        "objective",
        "objective_value",
        "contacts",
        "residual",
        "solver",
        "analytic",
    ] {
        assert!(v.get(key).is_some(), "solution lacks {key}");
    }
    assert_eq!(v["solver"]["path"], "screw");
    assert_eq!(v["analytic"]["status"], "ok");
    assert_eq!(v["contacts"].as_array().unwrap().len(), 3);
}

#[test]
fn solve_flags_override_objective_and_path() {
    let r = run(&[
        "solve",
        "problems/tripod_sphere.json",
        "--json",
        "--path",
        "general",
        "--objective",
        "min_force_norm",
    ]);
    assert_eq!(r.code, 0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["solver"]["path"], "general");
    assert_eq!(v["objective"], "min_force_norm");
    // --path screw where it cannot apply is an input error naming the flag.
    let r = run(&["solve", "problems/planar_tripod.json", "--path", "screw"]);
    assert_eq!(r.code, 2);
    assert!(r.stdout.is_empty());
    assert!(
        r.stderr.contains("--path screw") && r.stderr.contains("coplanar"),
        "{}",
        r.stderr
    );
    // An unknown objective is a usage error.
    let r = run(&[
        "solve",
        "problems/tripod_sphere.json",
        "--objective",
        "min_cost",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stdout.is_empty());
}

#[test]
fn infeasible_and_fallback_outputs() {
    let r = run(&["solve", "problems/heavy_infeasible.json"]);
    assert_eq!(r.code, 0, "infeasible is a conclusion");
    golden("solve_heavy_infeasible.txt", &r.stdout);
    let r = run(&["solve", "problems/heavy_infeasible.json", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["status"], "infeasible");
    assert_certificate("problems/heavy_infeasible.json", &v);
    assert!(v["objective_value"].is_null() && v["residual"].is_null());
    assert_eq!(v["contacts"], serde_json::json!([]));
    assert!(v["escape_twist"]["angular"].is_array());
    assert_eq!(
        v["analytic"]["status"], "ok",
        "the analytic section does not depend on feasibility"
    );
    let r = run(&["solve", "problems/planar_tripod.json", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["solver"]["fallback"], "coplanar_normals");
    assert_eq!(v["analytic"]["status"], "coplanar_normals");
    assert!(v["analytic"]["dual_multipliers"].is_null());
    // Not three contacts: no analytic object at all.
    let r = run(&["solve", "problems/box_four_fingers.json", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v.get("analytic").is_none());
}

#[test]
fn analyze_and_locate() {
    for (file, golden_name) in [
        ("problems/tripod_sphere.json", "analyze_tripod_sphere.txt"),
        (
            "problems/form_closure_frictionless.json",
            "analyze_form_closure.txt",
        ),
    ] {
        let r = run(&["analyze", file]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        golden(golden_name, &r.stdout);
    }
    let r = run(&["analyze", "problems/tripod_sphere.json", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["grasp_matrix"]["rank"], 6);
    assert_eq!(v["force_closure"]["is_force_closure"], true);
    assert_eq!(v["closed_form"]["status"], "ok");
    assert!(v["closed_form"]["biorthogonality"].as_f64().unwrap() < 1e-12);
    let r = run(&["locate", "problems/locate_third_finger.json", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    golden_json("locate_third_finger.json", &r.stdout);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let cands = v["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 2);
    for c in cands {
        for key in [
            "position",
            "normal",
            "push_direction",
            "friction_needed",
            "force_closure",
        ] {
            assert!(c.get(key).is_some(), "candidate lacks {key}");
        }
    }
    let r = run(&["locate", "problems/locate_third_finger.json"]);
    golden("locate_third_finger.txt", &r.stdout);
    // No object: exit 2, naming the field.
    let r = run(&["locate", "problems/quadruped_ground.json"]);
    assert_eq!(r.code, 2);
    assert!(
        r.stdout.is_empty() && r.stderr.contains("object:"),
        "{}",
        r.stderr
    );
}

#[test]
fn validate_reports_each_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        r#"{"contacts": [], "external_wrench": {"force": [0, 0, 1]}}"#,
    )
    .unwrap();
    let r = run(&[
        "validate",
        "problems/tripod_sphere.json",
        bad.to_str().unwrap(),
        "problems/quadruped_ground.json",
    ]);
    assert_eq!(r.code, 2, "one file is invalid");
    let expected = format!(
        "problems/tripod_sphere.json: ok\n{}: contacts: needs at least one entry\nproblems/quadruped_ground.json: ok\n",
        bad.display()
    );
    assert_eq!(r.stdout, expected);
    // Every error of a file, one line each, in document order.
    let many = dir.path().join("many.json");
    std::fs::write(
        &many,
        r#"{"contacts": [{"position": [0, 0], "normal": [1, 0, 0], "friction": -1},
                         {"position": [0, 0, 0], "normal": [0, 0, 0], "friction": 0.5}],
            "external_wrench": {"force": [0, 0, "x"]}, "objectiv": 1}"#,
    )
    .unwrap();
    let r = run(&["validate", many.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    let lines: Vec<&str> = r.stdout.lines().collect();
    let m = many.display().to_string();
    assert_eq!(
        lines,
        [
            format!(
                "{m}: objectiv: is not a field of format 1 (expected one of format, name, contacts, external_wrench, objective, friction_margin, object, agents, disturbance)"
            ),
            format!("{m}: contacts[0].position: must have 3 entries, found 2"),
            format!("{m}: contacts[0].friction: must be >= 0, got -1"),
            format!("{m}: contacts[1].normal: must be non-zero"),
            format!("{m}: external_wrench.force[2]: expected a number, found a string"),
        ],
        "{}",
        r.stdout
    );
    let mut all: Vec<String> = std::fs::read_dir("problems")
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".json"))
        .collect();
    all.sort();
    let mut args = vec!["validate"];
    args.extend(all.iter().map(String::as_str));
    let r = run(&args);
    assert_eq!(r.code, 0, "{}", r.stdout);
    golden("validate_problems.txt", &r.stdout);
}

#[test]
fn bench_prints_one_json_line_per_file() {
    let r = run(&[
        "bench",
        "problems/tripod_sphere.json",
        "problems/box_four_fingers.json",
        "--repeat",
        "5",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert_eq!(lines.len(), 2);
    for (line, path) in lines.iter().zip(["screw", "general"]) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["repeat"], 5);
        assert_eq!(v["path"], path);
        let (median, min) = (
            v["median_s"].as_f64().unwrap(),
            v["min_s"].as_f64().unwrap(),
        );
        assert!(min > 0.0 && min <= median);
        assert!(v["iterations"].as_u64().unwrap() > 0);
        assert!(v["file"].as_str().unwrap().ends_with(".json"));
    }
}

#[test]
fn generate_then_batch_directories_and_jsonl() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grasps = d.join("grasps");
    let lines = d.join("grasps.jsonl");
    for out in [&grasps, &lines] {
        let r = run(&[
            "generate",
            "--count",
            "40",
            "--contacts",
            "4",
            "--models",
            "mixed",
            "--shape",
            "mixed",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    // A broken file in the directory: its line says so; the batch goes on.
    std::fs::write(grasps.join("zz_broken.json"), "{ not json").unwrap();
    let out = d.join("solutions.jsonl");
    let r = run(&[
        "batch",
        grasps.to_str().unwrap(),
        lines.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert_eq!(r.code, 2, "one input is invalid: {}", r.stderr);
    assert!(r.stdout.is_empty());
    let text = std::fs::read_to_string(&out).unwrap();
    let sols: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(sols.len(), 81);
    let invalid: Vec<&serde_json::Value> = sols
        .iter()
        .filter(|s| s["status"] == "invalid_input")
        .collect();
    assert_eq!(invalid.len(), 1);
    assert!(
        invalid[0]["file"]
            .as_str()
            .unwrap()
            .ends_with("zz_broken.json")
    );
    assert!(
        sols.iter().filter(|s| s["line"].is_u64()).count() == 40,
        "jsonl lines carry their line number"
    );
    // The directory and the jsonl hold the same 40 problems: the same answers.
    let by_status = |from: &[serde_json::Value]| {
        from.iter()
            .map(|s| s["status"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(by_status(&sols[..40]), by_status(&sols[41..]));
    // The summary on stderr counts them.
    let summary = r.stderr.lines().last().unwrap();
    assert!(
        summary.starts_with("screwgrasp batch: 81 problems"),
        "{summary}"
    );
    assert!(summary.contains("1 invalid"));
    // With the broken file gone, exit 0 (solver failures would make it 1).
    std::fs::remove_file(grasps.join("zz_broken.json")).unwrap();
    let r = run(&["batch", grasps.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 40);
}

#[test]
fn every_command_has_help_with_an_example() {
    for cmd in [
        "solve", "analyze", "locate", "batch", "bench", "validate", "generate",
    ] {
        let r = run(&[cmd, "--help"]);
        assert_eq!(r.code, 0);
        assert!(r.stdout.contains("Example"), "{cmd} --help has no example");
    }
    let r = run(&["--help"]);
    assert!(r.stdout.contains("Exit codes"));
    let r = run(&[]);
    assert_eq!(r.code, 2, "no command is a usage error");
    assert!(r.stdout.is_empty());
}

#[test]
fn a_closed_pipe_is_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let lines = dir.path().join("many.jsonl");
    let r = run(&[
        "generate",
        "--count",
        "2000",
        "--contacts",
        "3",
        lines.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0);
    for args in [
        vec!["batch", lines.to_str().unwrap()],
        vec!["solve", "problems/tripod_sphere.json", "--json"],
    ] {
        let mut child = bin()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away at once
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !stderr.contains("panicked") && !stderr.contains("Broken pipe"),
            "{stderr}"
        );
    }
}

/// A problem file with `body` as its text, for the table below.
fn file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

const GOOD_CONTACT: &str = r#"{"position": [0.05, 0, 0], "normal": [-1, 0, 0], "friction": 0.5}"#;

fn with_contact(contact: &str) -> String {
    format!(
        r#"{{"contacts": [{GOOD_CONTACT}, {contact}], "external_wrench": {{"force": [0, 0, -1]}}}}"#
    )
}

fn with_top(extra: &str) -> String {
    format!(
        r#"{{"contacts": [{GOOD_CONTACT}], "external_wrench": {{"force": [0, 0, -1]}}, {extra}}}"#
    )
}

#[test]
fn a_byte_order_mark_is_skipped_and_errors_point_past_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("problems/tripod_sphere.json").unwrap();
    let marked = file(dir.path(), "bom.json", &format!("\u{feff}{text}"));
    let plain = run(&["solve", "problems/tripod_sphere.json", "--json"]);
    let r = run(&["solve", marked.to_str().unwrap(), "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let value = |out: &str| {
        let v: serde_json::Value = serde_json::from_str(out).unwrap();
        v["objective_value"].as_f64().unwrap()
    };
    assert_eq!(value(&r.stdout), value(&plain.stdout));
    // A syntax error on the first line is placed as an editor shows it.
    let broken = file(dir.path(), "broken.json", "\u{feff}{\"contacts\": [ }");
    let r = run(&["solve", broken.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("(line 1, column 16)"), "{}", r.stderr);
}

#[test]
fn broken_inputs_exit_2_with_one_line_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let deep = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "syntax",
            r#"{"contacts": [ }"#.into(),
            "(line 1, column 16)",
        ),
        (
            "empty",
            String::new(),
            "EOF while parsing a value (line 1, column 0)",
        ),
        (
            "not_json",
            "hello, grasp".into(),
            "expected value (line 1, column 1)",
        ),
        (
            "top_level_array",
            format!("[{}]", with_top(r#""name": "t""#)),
            "expected a JSON object (problem format 1), found an array",
        ),
        (
            "top_level_number",
            "42".into(),
            "expected a JSON object (problem format 1), found a number",
        ),
        (
            "unknown_wrench_field",
            format!(
                r#"{{"contacts": [{GOOD_CONTACT}], "external_wrench": {{"force": [0, 0, 1], "torq": [0, 0, 0]}}}}"#
            ),
            "external_wrench.torq: is not a field",
        ),
        (
            "trailing",
            format!("{} x", with_top(r#""name": "t""#)),
            "trailing characters",
        ),
        (
            "deep_nesting",
            deep,
            "[0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0][0]…: recursion limit",
        ),
        (
            "missing_contacts",
            r#"{"external_wrench": {"force": [0, 0, 1]}}"#.into(),
            "contacts: is required",
        ),
        (
            "missing_wrench",
            format!(r#"{{"contacts": [{GOOD_CONTACT}]}}"#),
            "external_wrench: is required",
        ),
        (
            "missing_force",
            format!(
                r#"{{"contacts": [{GOOD_CONTACT}], "external_wrench": {{"torque": [0, 0, 1]}}}}"#
            ),
            "external_wrench.force: is required",
        ),
        (
            "missing_position",
            with_contact(r#"{"normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position: is required",
        ),
        (
            "missing_normal",
            with_contact(r#"{"position": [0, 0, 0], "friction": 0.5}"#),
            "contacts[1].normal: is required",
        ),
        (
            "missing_friction",
            with_contact(r#"{"position": [0, 0, 0], "normal": [1, 0, 0]}"#),
            "contacts[1].friction: is required",
        ),
        (
            "missing_gamma",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "model": "soft", "friction": 0.5}"#,
            ),
            "contacts[1].torsional_friction: is required",
        ),
        (
            "unknown_top",
            with_top(r#""objectiv": "min_normal_sum""#),
            "objectiv: is not a field",
        ),
        (
            "unknown_contact",
            with_contact(r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "frictoin": 0.5}"#),
            "contacts[1].frictoin: is not a field",
        ),
        (
            "unknown_model",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "model": "hard", "friction": 0.5}"#,
            ),
            "contacts[1].model:",
        ),
        (
            "unknown_objective",
            with_top(r#""objective": "min_cost""#),
            "objective:",
        ),
        (
            "newer_format",
            with_top(r#""format": 2"#),
            "format: format 2 is newer",
        ),
        (
            "bad_format",
            with_top(r#""format": "1""#),
            "format: must be 1",
        ),
        (
            // A version past 64 bits is a later version too (it was "must
            // be 1"), shown as JSON reads it.
            "huge_format",
            with_top(r#""format": 18446744073709551617"#),
            "format: format 1.8446744073709552e+19 is newer",
        ),
        (
            "fractional_format",
            with_top(r#""format": 1.5"#),
            "format: must be 1",
        ),
        (
            "zero_normal",
            with_contact(r#"{"position": [0, 0, 0], "normal": [0, 0, 0], "friction": 0.5}"#),
            "contacts[1].normal: must be non-zero",
        ),
        (
            // Two values for one field: which one was meant is not ours to
            // guess.
            "duplicate_field",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "friction": 0.5, "friction": 0.9}"#,
            ),
            "contacts[1]: duplicate field `friction`",
        ),
        (
            // A number far out of range is shown in exponent form, so the
            // line stays one short line.
            "huge_position",
            with_contact(r#"{"position": [1e300, 0, 0], "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position[0]: must be 0 or a finite number of magnitude 1e-100 to 1e100, got 1e300",
        ),
        (
            "negative_mu",
            with_contact(r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "friction": -0.5}"#),
            "contacts[1].friction: must be",
        ),
        (
            "negative_gamma",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "model": "soft", "friction": 0.5, "torsional_friction": -1}"#,
            ),
            "contacts[1].torsional_friction: must be",
        ),
        (
            "min_above_max",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "friction": 0.5, "min_normal_force": 3, "max_normal_force": 2}"#,
            ),
            "contacts[1].max_normal_force: must be >=",
        ),
        (
            "negative_min",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "friction": 0.5, "min_normal_force": -1}"#,
            ),
            "contacts[1].min_normal_force: must be",
        ),
        (
            "margin_one",
            with_top(r#""friction_margin": 1.0"#),
            "friction_margin: must be in [0, 1)",
        ),
        (
            "margin_negative",
            with_top(r#""friction_margin": -0.1"#),
            "friction_margin: must be in [0, 1)",
        ),
        (
            "no_contacts",
            r#"{"contacts": [], "external_wrench": {"force": [0, 0, 1]}}"#.into(),
            "contacts: needs at least one entry",
        ),
        (
            "wrong_type",
            with_contact(r#"{"position": "here", "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position: expected an array of numbers, found a string",
        ),
        (
            "null_number",
            with_contact(r#"{"position": [0, null, 0], "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position[1]: expected a number, found null",
        ),
        (
            "short_vector",
            with_contact(r#"{"position": [0, 0, 0], "normal": [1, 0], "friction": 0.5}"#),
            "contacts[1].normal: must have 3 entries, found 2",
        ),
        (
            "long_vector",
            with_contact(r#"{"position": [0, 0, 0, 1], "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position:",
        ),
        (
            "overflow",
            with_contact(r#"{"position": [0, 0, 1e999], "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position[2]: number out of range",
        ),
        (
            "nan_literal",
            with_contact(r#"{"position": [0, 0, NaN], "normal": [1, 0, 0], "friction": 0.5}"#),
            "contacts[1].position[2]:",
        ),
        (
            "friction_on_frictionless",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "model": "frictionless", "friction": 0.5}"#,
            ),
            "contacts[1].friction: does not apply",
        ),
        (
            "gamma_on_point",
            with_contact(
                r#"{"position": [0, 0, 0], "normal": [1, 0, 0], "friction": 0.5, "torsional_friction": 0.01}"#,
            ),
            "contacts[1].torsional_friction: does not apply",
        ),
        (
            "negative_radius",
            with_top(r#""object": {"shape": "sphere", "center": [0, 0, 0], "radius": -1}"#),
            "object.radius: must be > 0, got -1",
        ),
        (
            // A length too small to use is refused for its size, and the
            // message does not offer 0, which a length cannot be.
            "tiny_radius",
            with_top(r#""object": {"shape": "sphere", "center": [0, 0, 0], "radius": 1e-300}"#),
            "object.radius: must be a finite number > 0 of magnitude 1e-100 to 1e100, got 1e-300",
        ),
        (
            "huge_negative_radius",
            with_top(r#""object": {"shape": "sphere", "center": [0, 0, 0], "radius": -1e300}"#),
            "object.radius: must be > 0, got -1e300",
        ),
        (
            "unknown_shape",
            with_top(r#""object": {"shape": "torus", "center": [0, 0, 0]}"#),
            "object.shape: `torus` is not known",
        ),
        (
            "reflection",
            with_top(
                r#""object": {"shape": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}"#,
            ),
            "object.rotation: is a reflection",
        ),
        (
            "not_a_rotation",
            with_top(
                r#""object": {"shape": "ellipsoid", "center": [0, 0, 0], "radii": [1, 1, 1], "rotation": [1, 2, 3, 4, 5, 6, 7, 8, 9]}"#,
            ),
            "object.rotation: is not a rotation",
        ),
        (
            "zero_axis",
            with_top(
                r#""object": {"shape": "cylinder", "center": [0, 0, 0], "axis": [0, 0, 0], "radius": 1, "half_height": 1}"#,
            ),
            "object.axis: must be non-zero",
        ),
        (
            "unknown_object_field",
            with_top(
                r#""object": {"shape": "sphere", "center": [0, 0, 0], "radius": 1, "colour": "red"}"#,
            ),
            "object.colour",
        ),
    ];
    assert!(cases.len() >= 25);
    let mut wrong = Vec::new();
    for (name, body, expected) in &cases {
        let p = file(d, &format!("{name}.json"), body);
        let r = run(&["solve", p.to_str().unwrap()]);
        assert_eq!(r.code, 2, "{name}: exit code (stderr: {})", r.stderr);
        assert!(
            r.stdout.is_empty(),
            "{name}: stdout must stay empty, got {}",
            r.stdout
        );
        assert_eq!(
            r.stderr.lines().count(),
            1,
            "{name}: one line, got {:?}",
            r.stderr
        );
        assert!(
            r.stderr.contains(&format!("{name}.json")),
            "{name}: names the file: {}",
            r.stderr
        );
        if !r.stderr.contains(expected) {
            wrong.push(format!("{name}: expected {expected:?} in {:?}", r.stderr));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // A directory and a missing file.
    for (arg, expected) in [
        (d.to_str().unwrap().to_string(), "is a directory"),
        (d.join("absent.json").display().to_string(), "no such file"),
    ] {
        let r = run(&["solve", &arg]);
        assert_eq!(r.code, 2);
        assert!(
            r.stdout.is_empty() && r.stderr.lines().count() == 1 && r.stderr.contains(expected),
            "{}",
            r.stderr
        );
    }
}

#[test]
fn batch_streams_ten_thousand_problems_in_flat_memory() {
    let dir = tempfile::tempdir().unwrap();
    let many = dir.path().join("many");
    let few = dir.path().join("few");
    for (out, count) in [(&many, "10000"), (&few, "1000")] {
        let r = run(&[
            "generate",
            "--count",
            count,
            "--contacts",
            "4",
            "--models",
            "mixed",
            out.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let out = dir.path().join("solutions.jsonl");
    let r = run(&[
        "batch",
        many.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.code == 0 || r.code == 1, "{}", r.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 10_000);
    let mut counts = std::collections::BTreeMap::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        *counts
            .entry(v["status"].as_str().unwrap().to_string())
            .or_insert(0usize) += 1;
    }
    let summary = r.stderr.lines().last().unwrap();
    for (status, n) in &counts {
        assert!(
            summary.contains(&format!("{n} {status}")),
            "{summary} vs {counts:?}"
        );
    }
    assert!(
        summary.starts_with("screwgrasp batch: 10000 problems"),
        "{summary}"
    );
    assert_eq!(counts.get("invalid_input"), None);
    // Streaming: ten times the problems, not ten times the memory.
    #[cfg(target_os = "linux")]
    {
        let sink = dir.path().join("sink.jsonl");
        let peak = |dir: &std::path::Path| {
            let (code, kib) = common::exit_and_peak_rss_kib(&[
                "batch".as_ref(),
                dir.as_os_str(),
                "--out".as_ref(),
                sink.as_os_str(),
            ]);
            assert!(code == 0 || code == 1, "batch exited {code}");
            kib
        };
        let (small, large) = (peak(&few), peak(&many));
        assert!(
            large < small + 16 * 1024,
            "peak RSS {large} KiB for 10 000 problems against {small} KiB for 1 000"
        );
    }
}

/// Lines of batch output with the timing (the one field that differs
/// between runs) removed.
fn untimed(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            if let Some(s) = v.get_mut("solver") {
                s["solve_time_s"] = serde_json::Value::Null;
            }
            v.to_string()
        })
        .collect()
}

#[test]
fn batch_resume_after_kill_9_gives_the_uninterrupted_output() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("grasps.jsonl");
    let (full, part) = (dir.path().join("full.jsonl"), dir.path().join("part.jsonl"));
    let s = |p: &Path| p.display().to_string();
    let r = run(&[
        "generate",
        "--count",
        "4000",
        "--contacts",
        "8",
        "--seed",
        "5",
        &s(&input),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = run(&["batch", &s(&input), "--out", &s(&full)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let expected = untimed(&std::fs::read_to_string(&full).unwrap());
    assert_eq!(expected.len(), 4000);
    // Killed part-way (SIGKILL: no chance to flush), then resumed.
    let mut child = bin()
        .args(["batch", &s(&input), "--out", &s(&part), "--jobs", "1"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::fs::metadata(&part).map_or(0, |m| m.len()) < 200_000 {
        assert!(started.elapsed().as_secs() < 60, "the batch wrote nothing");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = std::fs::read(&part).unwrap();
    let kept = killed.iter().filter(|b| **b == b'\n').count();
    assert!(kept > 0 && kept < 4000, "killed after {kept} lines");
    // A torn last line, as a power cut leaves one: cut mid-line.
    let torn = killed.len() - 17;
    std::fs::write(&part, &killed[..torn]).unwrap();
    let r = run(&["batch", &s(&input), "--out", &s(&part), "--resume"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("kept from the stopped run"),
        "{}",
        r.stderr
    );
    let resumed = untimed(&std::fs::read_to_string(&part).unwrap());
    assert_eq!(resumed.len(), expected.len(), "no line lost or duplicated");
    for (k, (a, b)) in resumed.iter().zip(&expected).enumerate() {
        assert_eq!(a, b, "line {}", k + 1);
    }
    // Resuming a finished run solves nothing more.
    let r = run(&["batch", &s(&input), "--out", &s(&part), "--resume"]);
    assert!(
        r.stderr.contains("batch: 0 problems after the 4000 kept"),
        "{}",
        r.stderr
    );
    assert_eq!(untimed(&std::fs::read_to_string(&part).unwrap()), expected);
}

#[test]
fn batch_never_writes_over_its_inputs() {
    // `--out` naming an input file, or a `*.json` file in an input
    // directory (there or not yet), is refused before anything is written:
    // once it truncated its own input and reported "0 problems".
    let dir = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.display().to_string();
    let input = dir.path().join("grasps.jsonl");
    let r = run(&["generate", "--count", "5", "--seed", "2", &s(&input)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let before = std::fs::read(&input).unwrap();
    let problems = dir.path().join("problems");
    std::fs::create_dir(&problems).unwrap();
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/tripod_sphere.json");
    std::fs::copy(bundled, problems.join("tripod.json")).unwrap();
    let aliased = format!("{}/../{}", s(&problems), "grasps.jsonl");
    // A hard link is the same file under another name (it once emptied
    // its input): the same inode is refused too.
    let linked = dir.path().join("linked.jsonl");
    std::fs::hard_link(&input, &linked).unwrap();
    for (inputs, out) in [
        (s(&input), s(&input)),
        (s(&input), aliased),
        (s(&input), s(&linked)),
        (s(&problems), s(&problems.join("tripod.json"))),
        (s(&problems), s(&problems.join("solutions.json"))),
    ] {
        for resume in [false, true] {
            let mut args = vec!["batch", &inputs, "--out", &out];
            if resume {
                args.push("--resume");
            }
            let r = run(&args);
            assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
            assert!(r.stderr.contains("is one of the inputs"), "{}", r.stderr);
        }
    }
    assert_eq!(
        std::fs::read(&input).unwrap(),
        before,
        "the input is intact"
    );
    assert!(!problems.join("solutions.json").exists());
    // Beside the directory, not in it, is fine.
    let r = run(&[
        "batch",
        &s(&problems),
        "--out",
        &s(&dir.path().join("out.json")),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

#[test]
fn batch_resume_keeps_only_lines_that_answer_their_problems() {
    // Each kept line must be the solution of the problem in its place
    // (its `file` and `line`); otherwise resuming is refused, naming the
    // line, and the output is left as it was.
    let dir = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.display().to_string();
    let input = dir.path().join("grasps.jsonl");
    let other = dir.path().join("other.jsonl");
    for p in [&input, &other] {
        let r = run(&["generate", "--count", "12", "--seed", "8", &s(p)]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let (full, foreign) = (dir.path().join("full.jsonl"), dir.path().join("o.jsonl"));
    assert_eq!(run(&["batch", &s(&input), "--out", &s(&full)]).code, 0);
    assert_eq!(run(&["batch", &s(&other), "--out", &s(&foreign)]).code, 0);
    let full_text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = full_text.lines().collect();
    let head = |n: usize| {
        lines[..n]
            .iter()
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    };
    let foreign_text = std::fs::read_to_string(&foreign).unwrap();
    // The fifth line's place, with no solution in it (or a made-up one).
    let fifth: serde_json::Value = serde_json::from_str(lines[4]).unwrap();
    let place = |extra: &str| {
        format!(
            "{{\"file\":{},\"line\":5{extra}}}\n",
            fifth["file"], // a JSON string, quoted
        )
    };
    for (kept, why) in [
        (head(4) + "garbage\n", "line 5 is not a solution line"),
        (head(4) + &place(""), "line 5 is not a solution line"),
        (
            head(4) + &place(",\"status\":\"optimal\",\"objective_value\":-999"),
            "line 5 is not a solution line",
        ),
        (
            head(4) + &place(",\"status\":\"done\",\"objective\":\"x\",\"contacts\":[]"),
            "line 5 is not a solution line",
        ),
        (
            head(4) + &place(",\"status\":\"optimal\",\"objective\":\"x\",\"contacts\":\"nope\""),
            "line 5 is not a solution line",
        ),
        (head(4) + "\n", "line 5 is not a solution line"),
        (
            head(3) + &head(3),
            "line 4 is not the solution of problem 4",
        ),
        (
            foreign_text
                .lines()
                .take(5)
                .map(|l| format!("{l}\n"))
                .collect(),
            "line 1 is not the solution of problem 1",
        ),
        (full_text.clone() + &full_text, "line 13 answers no problem"),
    ] {
        let part = dir.path().join("part.jsonl");
        std::fs::write(&part, &kept).unwrap();
        let r = run(&["batch", &s(&input), "--out", &s(&part), "--resume"]);
        assert_eq!(r.code, 2, "{why}: {}", r.stderr);
        assert!(r.stderr.contains(why), "expected {why:?} in {}", r.stderr);
        assert_eq!(
            std::fs::read_to_string(&part).unwrap(),
            kept,
            "left as it was"
        );
    }
    // A kept line of an invalid problem counts as the whole run would: the
    // resumed run exits 2, and its summary says so.
    let broken = dir.path().join("broken.jsonl");
    let mut problems: Vec<String> = std::fs::read_to_string(&input)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    problems[1] = "{}".into();
    std::fs::write(&broken, problems.join("\n") + "\n").unwrap();
    let out = dir.path().join("broken_out.jsonl");
    assert_eq!(run(&["batch", &s(&broken), "--out", &s(&out)]).code, 2);
    let whole = std::fs::read_to_string(&out).unwrap();
    let first_three: String = whole.lines().take(3).map(|l| format!("{l}\n")).collect();
    std::fs::write(&out, first_three).unwrap();
    let r = run(&["batch", &s(&broken), "--out", &s(&out), "--resume"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains(", 1 invalid (the kept lines included)"),
        "{}",
        r.stderr
    );
    assert_eq!(
        untimed(&std::fs::read_to_string(&out).unwrap()),
        untimed(&whole)
    );
}

#[test]
fn the_analytic_comparison_reads_right_for_every_load() {
    // The bundled tripod under no load, a pure couple and with its friction
    // taken away: no NaN% or -inf% saving, and a frictionless finger that
    // needs tangential force is said to lack friction, not to pull (its
    // analytic normal forces are positive). The report's verdict agrees.
    let dir = tempfile::tempdir().unwrap();
    let base = bundled_tripod();
    let variant = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = base.clone();
        edit(&mut v);
        let path = dir.path().join(format!("{name}.json"));
        std::fs::write(&path, v.to_string()).unwrap();
        path.display().to_string()
    };
    let zero = variant("zero", &|v| {
        v["external_wrench"] = serde_json::json!({"force": [0, 0, 0]})
    });
    let couple = variant("couple", &|v| {
        v["external_wrench"] = serde_json::json!({"force": [0, 0, 0], "torque": [0, 0, 0.1]})
    });
    let frictionless = variant("frictionless", &|v| {
        for c in v["contacts"].as_array_mut().unwrap() {
            c["model"] = "frictionless".into();
            c.as_object_mut().unwrap().remove("friction");
            c.as_object_mut().unwrap().remove("torsional_friction");
        }
    });
    for f in [&zero, &couple, &frictionless] {
        let r = run(&["solve", f]);
        assert!(r.code <= 1, "{f}: {}", r.stderr);
        assert!(
            !r.stdout.contains("NaN") && !r.stdout.contains("inf%"),
            "{f}:\n{}",
            r.stdout
        );
    }
    let r = run(&["solve", &frictionless]);
    assert!(
        r.stdout
            .contains("contact 0 (it needs friction and has none)"),
        "{}",
        r.stdout
    );
    assert!(!r.stdout.contains("pull"), "{}", r.stdout);
    let r = run(&["solve", &couple]);
    assert!(
        r.stdout.contains("friction with no normal force"),
        "{}",
        r.stdout
    );
    let r = run(&["solve", &zero]);
    assert!(
        r.stdout.contains("it holds without slipping"),
        "{}",
        r.stdout
    );
    // A lower bound the analytic allocation breaks makes the optimum need
    // more, said as such (once "needs -171.4% less").
    let squeezed = variant("squeezed", &|v| {
        for c in v["contacts"].as_array_mut().unwrap() {
            c["min_normal_force"] = 30.0.into();
        }
    });
    let r = run(&["solve", &squeezed]);
    let line = r
        .stdout
        .lines()
        .find(|l| l.contains("analytic allocation"))
        .unwrap_or_default();
    assert!(
        line.contains("% more") && !line.contains('-') && !line.contains("less"),
        "{}",
        r.stdout
    );
    let md = report_md(dir.path());
    assert!(!md.contains("NaN"), "{md}");
    let row = |name: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_default()
            .to_string()
    };
    assert!(
        row("frictionless").contains("slips") && !row("frictionless").contains("pulls"),
        "{}",
        row("frictionless")
    );
    assert!(row("zero").contains("holds"), "{}", row("zero"));
}

#[test]
fn every_command_exits_1_on_solver_trouble() {
    // The bundled tripod with its third finger soft, of torsional
    // coefficient 1e20 m: beyond what either engine resolves
    // (tests/degenerate.rs), so a solver failure, which solve, rank, bench
    // and locate (the third contact is its finger's template) all report
    // with exit 1 (rank, bench and locate once exited 0). Should the
    // engines learn to solve it, this test needs a harder input: the first
    // finger so, solved since the screw path's map and load share a frame.
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    v["contacts"][2]["model"] = "soft".into();
    v["contacts"][2]["torsional_friction"] = 1e20.into();
    let f = dir.path().join("spin.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let f = f.display().to_string();
    let r = run(&["solve", &f, "--json"]);
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("\"solver_failure\""), "{}", r.stdout);
    for args in [
        vec!["rank", &f, "problems/tripod_sphere.json"],
        vec!["rank", &f, "problems/tripod_sphere.json", "--json"],
        vec!["bench", &f, "--repeat", "1"],
        vec!["locate", &f],
        vec!["locate", &f, "--json"],
    ] {
        let r = run(&args);
        assert_eq!(r.code, 1, "{args:?}: {}{}", r.stdout, r.stderr);
    }
}

#[test]
fn errors_echoing_the_input_stay_one_short_line() {
    // Names from the file are echoed in errors: a newline or an escape
    // sequence in them once split the line or reached the terminal, and a
    // 100 000-character model name made a 100 000-character line.
    let dir = tempfile::tempdir().unwrap();
    let base = bundled_tripod();
    let mut key = base.clone();
    key["a\nb\u{1b}[31m"] = 1.into();
    let mut model = base.clone();
    model["contacts"][1]["model"] = "\u{1b}[2Jpoint\nsecond line".into();
    let mut long = base;
    long["contacts"][2]["model"] = "k".repeat(100_000).into();
    for (name, v, field) in [
        ("key", key, "a\\nb\\u{1b}[31m"),
        ("model", model, "contacts[1].model"),
        ("long", long, "contacts[2].model"),
    ] {
        let f = dir.path().join(format!("{name}.json"));
        std::fs::write(&f, v.to_string()).unwrap();
        let f = f.display().to_string();
        for (args, text) in [
            (vec!["solve", &f], "stderr"),
            (vec!["validate", &f], "stdout"),
        ] {
            let r = run(&args);
            assert_eq!(r.code, 2, "{args:?}");
            let said = if text == "stderr" {
                &r.stderr
            } else {
                &r.stdout
            };
            assert_eq!(said.lines().count(), 1, "{args:?}: {said:?}");
            assert!(
                !said.trim_end().chars().any(char::is_control),
                "{args:?}: {said:?}"
            );
            assert!(
                said.chars().count() < 600,
                "{args:?}: {} characters",
                said.len()
            );
            assert!(said.contains(field), "{args:?}: {said:?}");
        }
    }
}

#[test]
fn validate_reports_agent_errors_beside_contact_errors() {
    // A bad contact once hid every error of the agents (checked only on a
    // valid grasp); they are now checked against the contacts the file
    // lists.
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    v["contacts"][0]["friction"] = (-1.0).into();
    v["agents"] = serde_json::json!([{"name": "a", "contacts": [7]}]);
    let f = dir.path().join("both.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let r = run(&["validate", &f.display().to_string()]);
    assert_eq!(r.code, 2);
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{}", r.stdout);
    assert!(
        lines[0].contains("contacts[0].friction: must be >= 0"),
        "{}",
        r.stdout
    );
    assert!(
        lines[1].contains("agents[0].contacts[0]: index 7 is out of range"),
        "{}",
        r.stdout
    );
}

/// `validate` on an invalid file: the run (exit code 2 checked) and the
/// field each line names, in order.
fn validate_fields(file: &Path) -> (Run, Vec<String>) {
    let r = run(&["validate", &file.display().to_string()]);
    assert_eq!(r.code, 2, "{}", r.stdout);
    let fields = r
        .stdout
        .lines()
        .map(|l| l.split(": ").nth(1).unwrap_or_default().to_string())
        .collect();
    (r, fields)
}

#[test]
fn validate_reports_every_error_of_a_contact() {
    // Each contact's first error once hid the rest (a zero normal its
    // negative friction; a missing torsional coefficient its bad position),
    // and a margin out of range went unjudged beside an unknown objective.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("many.json");
    std::fs::write(
        &f,
        r#"{"contacts": [{"position": [0, 0], "normal": [0, 0, 0], "friction": -1, "model": "soft"},
                         {"position": [0, 0, 0], "normal": [0, 0, 1], "friction": 0.5, "min_normal_force": -1, "max_normal_force": -2},
                         {"position": [0, 0, 0], "normal": [0, 0, 1], "friction": "x"},
                         {"position": [0, 0, 0], "normal": [0, 0, 1], "model": "soft", "friction": 0.5, "torsional_friction": null}],
            "external_wrench": {"force": [0, 0, -1]}, "friction_margin": 2, "objective": "x"}"#,
    )
    .unwrap();
    let (r, fields) = validate_fields(&f);
    assert_eq!(
        fields,
        [
            "contacts[0].position",
            "contacts[0].torsional_friction",
            "contacts[0].normal",
            "contacts[0].friction",
            "contacts[1].min_normal_force",
            "contacts[1].max_normal_force",
            // An unreadable coefficient is named once, not also as missing.
            "contacts[2].friction",
            "contacts[3].torsional_friction",
            "objective",
            "friction_margin",
        ],
        "{}",
        r.stdout
    );
}

#[test]
fn names_from_the_file_reach_the_terminal_escaped() {
    // A problem or agent name with an escape sequence, a carriage return or
    // a newline once reached the terminal raw in `solve`'s, `analyze`'s and
    // `locate`'s text: it clears screens and forges lines.
    let dir = tempfile::tempdir().unwrap();
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/two_link_pinch.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(bundled).unwrap()).unwrap();
    v["name"] = "x\u{1b}[2J\ry".into();
    v["agents"][0]["name"] = "left\n\u{1b}[31mred".into();
    let f = dir.path().join("names.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let f = f.display().to_string();
    for args in [vec!["solve", &f], vec!["analyze", &f]] {
        let r = run(&args);
        assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
        assert!(
            !r.stdout.contains('\u{1b}') && !r.stdout.contains('\r'),
            "{args:?}: {:?}",
            r.stdout
        );
        assert!(
            r.stdout.contains("x\\u{1b}[2J\\ry"),
            "{args:?}: {}",
            r.stdout
        );
    }
    let r = run(&["solve", &f]);
    assert!(r.stdout.contains("left\\n\\u{1b}[31mred"), "{}", r.stdout);
}

#[test]
fn bench_and_report_answer_what_solve_answers_for_a_disturbance() {
    // The bundled tripod with 20 N finger limits and a listed extra 100 N
    // down: the nominal load is held, the heavier one is not. `solve` says
    // infeasible; `bench` said optimal and `report` "holds" (both solved
    // the nominal load alone).
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    for c in v["contacts"].as_array_mut().unwrap() {
        c["max_normal_force"] = 20.0.into();
    }
    v["disturbance"] =
        serde_json::json!({"wrenches": [{"force": [0, 0, 0]}, {"force": [0, 0, -100]}]});
    let f = dir.path().join("heavier.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let f = f.display().to_string();
    let solved: serde_json::Value =
        serde_json::from_str(&run(&["solve", &f, "--json"]).stdout).unwrap();
    assert_eq!(solved["status"], "infeasible");
    let r = run(&["bench", &f, "--repeat", "1"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let line: serde_json::Value = serde_json::from_str(r.stdout.trim()).unwrap();
    assert_eq!(line["status"], "infeasible", "{}", r.stdout);
    let md = report_md(dir.path());
    let row = md
        .lines()
        .find(|l| l.starts_with("| heavier"))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(row.contains("infeasible"), "{row}");
}

#[test]
fn validate_reports_every_agents_error_and_the_joint_limit() {
    // The first agent's error hid every later agent's; 200 000 joints
    // passed validation and aborted `solve` asking for a terabyte.
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    v["agents"] = serde_json::json!([
        {"name": "a", "contacts": [0], "max_total_normal_force": -1},
        {"name": "b", "contacts": [1], "contact_jacobian": [[1], [0], [0]], "max_joint_torque": [0.3], "joint_torque_bias": [1]},
        {"name": "c", "contacts": [2], "contact_jacobian": vec![vec![0.01; 1100]; 3]}
    ]);
    let f = dir.path().join("agents.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let (r, fields) = validate_fields(&f);
    assert_eq!(
        fields,
        [
            "agents[0].max_total_normal_force",
            "agents[1].joint_torque_bias[0]",
            "agents[2].contact_jacobian"
        ],
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains("joints to 1100, more than the limit of 1024"),
        "{}",
        r.stdout
    );
    let s = run(&["solve", &f.display().to_string()]);
    assert_eq!(s.code, 2);
    assert_eq!(s.stderr.lines().count(), 1, "{}", s.stderr);
}

#[test]
fn usage_errors_are_one_line_and_a_broken_link_gets_its_line() {
    // clap printed three to five lines; `batch` on a directory dropped a
    // broken `*.json` link without a word.
    let tripod = "problems/tripod_sphere.json";
    for (args, says) in [
        (vec!["solve", tripod, "--objective", "bogus"], "bogus"),
        (vec!["solve"], "<FILE>"),
        (vec!["frobnicate"], "frobnicate"),
    ] {
        let r = run(&args);
        assert_eq!(r.code, 2, "{args:?}");
        assert_eq!(r.stderr.lines().count(), 1, "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.starts_with("screwgrasp: ") && r.stderr.contains(says),
            "{}",
            r.stderr
        );
    }
    assert_eq!(run(&["solve", "--help"]).code, 0);
    #[cfg(unix)]
    {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(tripod, dir.path().join("a.json")).unwrap();
        std::os::unix::fs::symlink(dir.path().join("gone.json"), dir.path().join("b.json"))
            .unwrap();
        let r = run(&["batch", &dir.path().display().to_string()]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        let lines: Vec<serde_json::Value> = r
            .stdout
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 2, "{}", r.stdout);
        assert_eq!(lines[1]["status"], "invalid_input");
        assert!(lines[1]["file"].as_str().unwrap().ends_with("b.json"));
    }
}

#[test]
fn validate_lists_every_width_and_sees_past_a_bad_format() {
    // A disturbance's first bad width hid the others, and `"format": "1"`
    // every error after it (only a later format ends the reading).
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    v["format"] = "1".into();
    v["contacts"][0]["friction"] = (-1.0).into();
    v["disturbance"] =
        serde_json::json!({"force_half_widths": [-1, 0, -2], "torque_half_widths": [-0.1, 0, 0]});
    let f = dir.path().join("many.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let (r, fields) = validate_fields(&f);
    assert_eq!(
        fields,
        [
            "format",
            "contacts[0].friction",
            "disturbance.force_half_widths[0]",
            "disturbance.force_half_widths[2]",
            "disturbance.torque_half_widths[0]"
        ],
        "{}",
        r.stdout
    );
    v["format"] = 2.into();
    std::fs::write(&f, v.to_string()).unwrap();
    let r = run(&["validate", &f.display().to_string()]);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_not_the_inputs_fault() {
    // Exit 1 (a failure that is not the input's), not 2, when writing the
    // output fails: /dev/full refuses every write with ENOSPC.
    let dir = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.display().to_string();
    let full = dir.path().join("full.jsonl");
    std::os::unix::fs::symlink("/dev/full", &full).unwrap();
    let r = run(&["generate", "--count", "3", &s(&full)]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("cannot write") && r.stderr.contains("No space"),
        "{}",
        r.stderr
    );
    let r = run(&["batch", "problems/tripod_sphere.json", "--out", &s(&full)]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    // Creating the output where it cannot be is the caller's: exit 2.
    let nowhere = dir.path().join("no/such/dir/out.jsonl");
    let r = run(&["generate", "--count", "3", &s(&nowhere)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
}

#[cfg(unix)]
#[test]
fn report_names_a_problem_file_it_cannot_read() {
    // "Every file of DIR": a broken `*.json` link was left out unseen.
    let dir = tempfile::tempdir().unwrap();
    let problems = dir.path().join("problems");
    std::fs::create_dir(&problems).unwrap();
    std::fs::copy("problems/tripod_sphere.json", problems.join("a.json")).unwrap();
    std::os::unix::fs::symlink(dir.path().join("gone"), problems.join("b.json")).unwrap();
    let (p, out) = (
        problems.display().to_string(),
        dir.path().join("out").display().to_string(),
    );
    let r = run(&["report", "--problems", &p, "--out", &out, "--repeat", "1"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("b.json: no such file"), "{}", r.stderr);
}

#[test]
fn check_judges_a_solution_file() {
    // `solve --json`'s own forces hold; the same forces at 99 % do not (1 %
    // of the load unbalanced); a malformed solution is exit 2 naming the
    // field.
    let dir = tempfile::tempdir().unwrap();
    let problem = "problems/two_link_pinch.json";
    let solved = run(&["solve", problem, "--json"]);
    assert_eq!(solved.code, 0, "{}", solved.stderr);
    let mut v: serde_json::Value = serde_json::from_str(&solved.stdout).unwrap();
    let write = |name: &str, v: &serde_json::Value| {
        let path = dir.path().join(name);
        std::fs::write(&path, v.to_string()).unwrap();
        path.display().to_string()
    };
    let ok = write("ok.json", &v);
    let r = run(&["check", problem, &ok, "--json"]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let c: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(c["passes"], true);
    assert!(c["residual"].as_f64().unwrap() <= 1e-12, "{c}");
    for contact in v["contacts"].as_array_mut().unwrap() {
        for x in contact["force"].as_array_mut().unwrap() {
            *x = (x.as_f64().unwrap() * 0.99).into();
        }
    }
    let short = write("short.json", &v);
    let r = run(&["check", problem, &short]);
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("the forces do not hold"), "{}", r.stdout);
    v["contacts"][1]["force"] = serde_json::json!([0.0, 0.0, "x"]);
    let bad = write("bad.json", &v);
    let r = run(&["check", problem, &bad]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("bad.json: contacts[1].force[2]: expected a number"),
        "{}",
        r.stderr
    );
    v["contacts"] = serde_json::json!([]);
    let empty = write("empty.json", &v);
    let r = run(&["check", problem, &empty]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("contacts: must have 2 entries, found 0"),
        "{}",
        r.stderr
    );
    // 99 % of the forces pass a tolerance of 2 % (a simulator's forces may
    // balance only loosely).
    let r = run(&["check", problem, &short, "--tolerance", "0.02"]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    // With a disturbance the forces answer the solution's worst-case load,
    // which must be one of the set's.
    let shoves = "problems/quadruped_shoves.json";
    let solved = run(&["solve", shoves, "--json"]);
    let mut w: serde_json::Value = serde_json::from_str(&solved.stdout).unwrap();
    let worst = write("worst.json", &w);
    assert_eq!(run(&["check", shoves, &worst]).code, 0);
    let nudged = w["worst_case"]["load"]["force"][0].as_f64().unwrap() + 1.0;
    w["worst_case"]["load"]["force"][0] = nudged.into();
    let moved = write("moved.json", &w);
    let r = run(&["check", shoves, &moved]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("worst_case.load: not one of the problem's loads"),
        "{}",
        r.stderr
    );
    w.as_object_mut().unwrap().remove("worst_case");
    let none = write("none.json", &w);
    let r = run(&["check", shoves, &none]);
    assert!(
        r.code == 2 && r.stderr.contains("worst_case.load: missing"),
        "{}",
        r.stderr
    );
    // A worst-case load given for a problem without a disturbance must be
    // its external_wrench; forces past 1e100 N are refused (their norm
    // overflowed and everything passed).
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ok).unwrap()).unwrap();
    v["worst_case"] = serde_json::json!({"load": {"force": [0.0, 0.0, -100.0]}});
    let other = write("other.json", &v);
    let r = run(&["check", problem, &other]);
    assert!(
        r.code == 2 && r.stderr.contains("the problem has no disturbance"),
        "{}",
        r.stderr
    );
    v.as_object_mut().unwrap().remove("worst_case");
    v["contacts"][0]["force"] = serde_json::json!([1e160, 0.0, 0.0]);
    let huge = write("huge.json", &v);
    let r = run(&["check", problem, &huge]);
    assert!(
        r.code == 2
            && r.stderr
                .contains("contacts[0].force[0]: has magnitude 1e160"),
        "{}",
        r.stderr
    );
    assert_eq!(c["balance_to_rounding"], false);
    // A squeeze 1e12 times the load between the parallel jaw's pads, which
    // cancels exactly: it holds, but only to the rounding of such forces,
    // and the output says so.
    let jaw = "problems/parallel_jaw_soft.json";
    let solved = run(&["solve", jaw, "--json"]);
    let mut j: serde_json::Value = serde_json::from_str(&solved.stdout).unwrap();
    for (i, sign) in [(0, -1.0), (1, 1.0)] {
        let x = j["contacts"][i]["force"][0].as_f64().unwrap();
        j["contacts"][i]["force"][0] = (x + sign * 1e13).into();
    }
    let squeezed = write("squeezed.json", &j);
    let r = run(&["check", jaw, &squeezed, "--json"]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let q: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(
        (&q["passes"], &q["balance_to_rounding"]),
        (&true.into(), &true.into()),
        "{q}"
    );
    let r = run(&["check", jaw, &squeezed]);
    assert!(
        r.stdout
            .contains("the forces hold to the rounding of forces"),
        "{}",
        r.stdout
    );
    // A zero or negative-zero tolerance is allowed, a negative one is not.
    assert_ne!(run(&["check", problem, &ok, "--tolerance", "0"]).code, 2);
    let r = run(&["check", problem, &ok, "--tolerance", "-1"]);
    assert!(
        r.code == 2 && r.stderr.contains("--tolerance: must be >= 0"),
        "{}",
        r.stderr
    );
}

#[test]
fn solve_overrides_the_friction_margin_and_iterations() {
    // --friction-margin 0.2 answers as the file with that margin written in
    // it does; out of [0, 1) it is a usage error naming the flag.
    let dir = tempfile::tempdir().unwrap();
    let mut v = bundled_tripod();
    v["friction_margin"] = 0.2.into();
    let with = dir.path().join("with.json");
    std::fs::write(&with, v.to_string()).unwrap();
    let value = |r: &Run| -> f64 {
        assert_eq!(r.code, 0, "{}", r.stderr);
        let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        s["objective_value"].as_f64().unwrap()
    };
    // The analytic section takes the overriding margin too.
    let analytic = |r: &Run| -> serde_json::Value {
        serde_json::from_str::<serde_json::Value>(&r.stdout).unwrap()["analytic"].clone()
    };
    assert_eq!(
        analytic(&run(&[
            "solve",
            "problems/tripod_sphere.json",
            "--json",
            "--friction-margin",
            "0.2"
        ])),
        analytic(&run(&["solve", &with.display().to_string(), "--json"]))
    );
    let flag = value(&run(&[
        "solve",
        "problems/tripod_sphere.json",
        "--json",
        "--friction-margin",
        "0.2",
        "--max-iterations",
        "50",
    ]));
    let file = value(&run(&["solve", &with.display().to_string(), "--json"]));
    let none = value(&run(&["solve", "problems/tripod_sphere.json", "--json"]));
    assert!(
        (flag - file).abs() <= 1e-9 * file && flag > none * 1.05,
        "{flag} {file} {none}"
    );
    for bad in ["1.5", "-0.1", "NaN"] {
        let r = run(&[
            "solve",
            "problems/tripod_sphere.json",
            "--friction-margin",
            bad,
        ]);
        assert_eq!(r.code, 2, "{bad}: {}", r.stderr);
        assert!(
            r.stderr.starts_with("screwgrasp: --friction-margin: "),
            "{}",
            r.stderr
        );
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
    }
}

#[test]
fn every_command_that_solves_takes_the_engine() {
    // clarabel is a choice wherever something is solved: batch, rank,
    // bench and locate answer with it, to the same values (1e-7).
    let files = [
        "problems/tripod_sphere.json",
        "problems/box_four_fingers.json",
    ];
    let values = |engine: &str| -> Vec<(String, f64)> {
        let r = run(&["batch", files[0], files[1], "--engine", engine]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        r.stdout
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                (
                    v["solver"]["engine"].as_str().unwrap().to_string(),
                    v["objective_value"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let (ours, theirs) = (values("structured"), values("clarabel"));
    for ((e1, a), (e2, b)) in ours.iter().zip(&theirs) {
        assert_eq!((e1.as_str(), e2.as_str()), ("structured", "clarabel"));
        assert!((a - b).abs() <= 1e-7 * a.abs(), "{a} {b}");
    }
    let r = run(&["bench", files[0], "--repeat", "2", "--engine", "clarabel"]);
    assert!(r.stdout.contains("\"engine\":\"clarabel\""), "{}", r.stdout);
    let order = |engine: &str| {
        let r = run(&[
            "rank",
            "problems/candidates/low.json",
            "problems/candidates/mid.json",
            "--json",
            "--engine",
            engine,
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        v["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["candidate"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(order("clarabel"), order("structured"));
    let r = run(&[
        "locate",
        "problems/locate_third_finger.json",
        "--engine",
        "clarabel",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = run(&["batch", files[0], "--engine", "fast"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    // `--path screw` where it does not apply: rank and locate name the
    // file and the flag (locate's allocations were silently dropped);
    // batch's line says it is the path, not the problem.
    let r = run(&["rank", files[0], files[1], "--path", "screw"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("box_four_fingers.json: --path screw: "),
        "{}",
        r.stderr
    );
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("problems/locate_third_finger.json").unwrap(),
    )
    .unwrap();
    v["contacts"][1]["model"] = "frictionless".into();
    v["contacts"][1].as_object_mut().unwrap().remove("friction");
    let slick = dir.path().join("slick.json");
    std::fs::write(&slick, v.to_string()).unwrap();
    let r = run(&["locate", &slick.display().to_string(), "--path", "screw"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("slick.json: --path screw: "),
        "{}",
        r.stderr
    );
    assert_eq!(run(&["locate", &slick.display().to_string()]).code, 0);
    let r = run(&["batch", files[1], "--path", "screw"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stdout
            .contains("\"error\":\"path: screw: the screw path does not apply"),
        "{}",
        r.stdout
    );
}

#[cfg(target_os = "linux")]
#[test]
fn file_names_that_are_not_utf8_stay_apart() {
    // As U+FFFD both names read `a�.json`: batch's `file` could not tell
    // them apart (nor --resume), and report's figures overwrote each other.
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let problems = dir.path().join("p");
    std::fs::create_dir(&problems).unwrap();
    for b in [0xFFu8, 0xFE] {
        let bytes = [b'a', b, b'.', b'j', b's', b'o', b'n'];
        let name = std::ffi::OsStr::from_bytes(&bytes);
        std::fs::copy("problems/tripod_sphere.json", problems.join(name)).unwrap();
    }
    let r = run(&["batch", &problems.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let files: Vec<String> = r
        .stdout
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["file"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(files.len(), 2);
    assert!(
        files[0].ends_with("a\\xFE.json") && files[1].ends_with("a\\xFF.json"),
        "{files:?}"
    );
    let out = dir.path().join("report");
    let r = run(&[
        "report",
        "--problems",
        &problems.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--repeat",
        "1",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let figures = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("grasp_a")
        })
        .count();
    assert_eq!(figures, 2);
}

#[test]
fn generate_refuses_to_leave_an_earlier_runs_problems_beside_its_own() {
    // Five problems, then three into the same directory: problems 3 and 4
    // of the first run would have been batched with the new three as one
    // set. The same count (or more) writes over them.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g").display().to_string();
    assert_eq!(run(&["generate", "--count", "5", &out]).code, 0);
    let r = run(&["generate", "--count", "3", "--seed", "9", &out]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("holds problem_000003.json and 1 more from an earlier run"),
        "{}",
        r.stderr
    );
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        5,
        "nothing written"
    );
    assert_eq!(
        run(&["generate", "--count", "5", "--seed", "9", &out]).code,
        0
    );
    let first = std::fs::read_to_string(Path::new(&out).join("problem_000000.json")).unwrap();
    assert!(first.contains("seed 9"), "written over: {first}");
}
