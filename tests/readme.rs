//! The README's command examples, run: every `$ screwgrasp …` line of a
//! ```text block is run (in a scratch directory that sees `problems/`;
//! a trailing `> FILE` writes its stdout there for the block's next lines),
//! and what follows it in the block is compared with what it prints
//! (stdout, then stderr), by the rules of `common/golden.rs`: numbers to
//! 1e-6, `...` for lines left out, `[..]` for anything; timings, iteration
//! counts and escape twists masked on both sides. So the README cannot
//! drift from the tool.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;
use common::golden::{compare_text, mask};

/// One example: the command line and the output the README shows.
struct Example {
    line: usize,
    args: Vec<String>,
    expected: String,
}

/// The examples of the README's ```text blocks, block by block.
fn examples(readme: &str) -> Vec<Vec<Example>> {
    let mut blocks = Vec::new();
    let mut current: Option<Vec<Example>> = None;
    for (i, line) in readme.lines().enumerate() {
        if line.starts_with("```") {
            match current.take() {
                Some(block) => blocks.push(block),
                None if line.trim() == "```text" => current = Some(Vec::new()),
                None => {}
            }
            continue;
        }
        let Some(block) = current.as_mut() else {
            continue;
        };
        if let Some(cmd) = line.strip_prefix("$ screwgrasp ") {
            block.push(Example {
                line: i + 1,
                args: cmd.split_whitespace().map(String::from).collect(),
                expected: String::new(),
            });
        } else if let Some(ex) = block.last_mut() {
            ex.expected.push_str(line);
            ex.expected.push('\n');
        }
    }
    blocks
}

/// `dir/*.ext` expanded as a shell would, in `cwd`; other arguments as they are.
fn expand(arg: &str, cwd: &Path) -> Vec<String> {
    let Some((dir, pattern)) = arg.rsplit_once('/').filter(|(_, p)| p.starts_with('*')) else {
        return vec![arg.to_string()];
    };
    let suffix = &pattern[1..];
    let mut files: Vec<String> = std::fs::read_dir(cwd.join(dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(suffix))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    files.sort();
    files
}

fn scratch() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    copy_tree(&root.join("problems"), &dir.path().join("problems"));
    let cwd = dir.path().to_path_buf();
    (dir, cwd)
}

/// Copies `from` into the new directory `to`, folders too (`candidates/`).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let p = entry.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_tree(&p, &target);
        } else {
            std::fs::copy(&p, target).unwrap();
        }
    }
}

#[test]
fn every_command_example_of_the_readme_prints_what_it_shows() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let blocks = examples(&readme);
    let count: usize = blocks.iter().map(Vec::len).sum();
    assert!(count >= 8, "only {count} examples found");
    let mut wrong = Vec::new();
    for block in blocks {
        // Each block in its own directory: a block's commands build on each other.
        let (_keep, cwd) = scratch();
        for ex in block {
            let mut args: Vec<String> = ex.args.iter().flat_map(|a| expand(a, &cwd)).collect();
            // `> FILE` at the end: stdout goes to the file (for the next
            // command of the block), and only stderr is shown.
            let redirect = args.iter().position(|a| a == ">").map(|i| {
                assert_eq!(
                    i + 2,
                    args.len(),
                    "README.md line {}: `> FILE` must end the command",
                    ex.line
                );
                let file = args[i + 1].clone();
                args.truncate(i);
                cwd.join(file)
            });
            let out = Command::cargo_bin("screwgrasp")
                .unwrap()
                .args(&args)
                .current_dir(&cwd)
                .output()
                .unwrap();
            let stdout = match &redirect {
                Some(file) => {
                    std::fs::write(file, &out.stdout).unwrap();
                    String::new()
                }
                None => String::from_utf8_lossy(&out.stdout).into_owned(),
            };
            let actual = format!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
            if let Err(diff) = compare_text(&mask(&ex.expected), &mask(&actual)) {
                wrong.push(format!(
                    "README.md line {}: screwgrasp {}\n{diff}",
                    ex.line,
                    ex.args.join(" ")
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n\n"));
}

#[test]
fn the_readme_shows_the_two_commands_and_the_build_time() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let first_block: Vec<&str> = readme
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap_or("")
        .lines()
        .filter(|l| !l.trim().is_empty())
        .collect();
    assert_eq!(
        first_block,
        [
            "cargo run --release -- solve problems/tripod_sphere.json",
            "cargo test --release"
        ]
    );
    let ci =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/run")).unwrap();
    assert!(
        ci.lines().any(|l| l.trim() == "cargo test --release"),
        ".ci/run runs the README's test command"
    );
    assert!(
        readme.contains("first build"),
        "the README says how long the first build takes"
    );
}
