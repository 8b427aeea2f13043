//! `screwgrasp report` on a small problem directory: the files it promises,
//! an HTML page that needs nothing outside itself and renders cleanly in
//! headless Chromium, every problem in the table with the numbers that
//! `solve --json` gives.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;

fn bin() -> Command {
    let mut c = Command::cargo_bin("screwgrasp").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `report --repeat N` from `problems` into `out`: it succeeds, writes
/// files and nothing on stdout; its `report.md`.
fn report(problems: &Path, out: &Path, repeat: &str) -> String {
    let r = bin()
        .args(["report", "--repeat", repeat, "--problems"])
        .arg(problems)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(r.stdout.is_empty(), "report writes files, not stdout");
    std::fs::read_to_string(out.join("report.md")).unwrap()
}

/// Chromium's console output (lines logged as `CONSOLE`) for a page, and a
/// screenshot of it; `None` when no Chromium is installed.
fn render(page: &Path, screenshot: &Path) -> Option<Vec<String>> {
    let exe = ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })?;
    let profile = tempfile::tempdir().ok()?;
    let out = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1200,6000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--screenshot={}", screenshot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .ok()?;
    let log = String::from_utf8_lossy(&out.stderr);
    Some(
        log.lines()
            .filter(|l| l.contains("CONSOLE"))
            .map(String::from)
            .collect(),
    )
}

/// Parses the problem table of report.md: its rows keyed by problem name.
fn table(md: &str) -> Vec<Vec<String>> {
    md.lines()
        .skip_while(|l| !l.starts_with("| problem |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn close(cell: &str, value: &serde_json::Value) -> bool {
    match (cell.parse::<f64>(), value.as_f64()) {
        (Ok(a), Some(b)) => (a - b).abs() <= 1e-4 * b.abs().max(1e-300),
        _ => cell == "–" && value.is_null(),
    }
}

#[test]
fn report_writes_a_self_contained_page_with_the_solved_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let problems = dir.path().join("problems");
    std::fs::create_dir(&problems).unwrap();
    let names = [
        "tripod_sphere",
        "planar_tripod",
        "heavy_infeasible",
        "quadruped_ground",
    ];
    for n in names {
        std::fs::copy(
            format!("problems/{n}.json"),
            problems.join(format!("{n}.json")),
        )
        .unwrap();
    }
    let out = dir.path().join("report");
    let md = report(&problems, &out, "2");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();

    // Every figure the Markdown links exists, and is inline in the HTML.
    let figures: Vec<&str> = md
        .lines()
        .filter_map(|l| l.strip_prefix("!["))
        .filter_map(|l| l.split("](").nth(1))
        .map(|l| l.trim_end_matches(')'))
        .collect();
    assert!(figures.len() >= names.len() + 3, "{figures:?}");
    for f in &figures {
        let svg = std::fs::read_to_string(out.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(svg.contains("<svg") && svg.len() > 500, "{f}");
    }
    assert_eq!(html.matches("<svg").count(), figures.len());
    for f in [
        "scaling.svg",
        "screw_vs_general.svg",
        "reusable.svg",
        "usage_tripod_sphere.svg",
        "grasp_quadruped_ground.svg",
    ] {
        assert!(figures.contains(&f), "{f} is not in the report");
    }
    // Nothing outside the page.
    for bad in [
        "src=", "href=", "url(", "@import", "<link", "<script", "<img", "<iframe",
    ] {
        assert!(
            !html.contains(bad),
            "the HTML references an external resource: {bad}"
        );
    }
    // The machine section.
    for what in [
        "CPU",
        "cores",
        "clarabel",
        "screwgrasp",
        "date",
        "iterative refinement",
    ] {
        assert!(md.contains(what), "machine section lacks {what}");
    }

    // Every problem is in the table, with the numbers solve --json gives.
    let rows = table(&md);
    assert_eq!(rows.len(), names.len());
    for row in &rows {
        let file = format!("problems/{}.json", row[0]);
        assert!(names.contains(&row[0].as_str()));
        let s = bin().args(["solve", "--json", &file]).output().unwrap();
        let v: serde_json::Value = serde_json::from_slice(&s.stdout).unwrap();
        assert_eq!(row[2], v["status"], "{file} status");
        assert_eq!(row[3], v["solver"]["path"], "{file} path");
        assert_eq!(row[4], v["solver"]["engine"], "{file} engine");
        assert_eq!(
            row[5],
            v["solver"]["iterations"].to_string(),
            "{file} iterations"
        );
        assert_eq!(row[7], v["objective"], "{file} objective");
        assert!(
            close(&row[8], &v["objective_value"]),
            "{file}: value {} vs {}",
            row[8],
            v["objective_value"]
        );
        let sum: serde_json::Value = v["contacts"].as_array().filter(|c| !c.is_empty()).map_or(
            serde_json::Value::Null,
            |c| {
                c.iter()
                    .map(|c| c["normal_force"].as_f64().unwrap())
                    .sum::<f64>()
                    .into()
            },
        );
        assert!(
            close(&row[9], &sum),
            "{file}: normal sum {} vs {sum}",
            row[9]
        );
        match v.get("analytic") {
            Some(a) if a["status"] == "ok" => assert!(
                close(&row[10], &a["normal_sum"]),
                "{file}: analytic {}",
                row[10]
            ),
            Some(a) => assert_eq!(row[10], a["status"]),
            None => assert_eq!(row[10], "–"),
        }
    }

    // Rendered in headless Chromium: no console errors; a screenshot kept.
    let shot = out.join("report.png");
    let Some(console) = render(&out.join("report.html"), &shot) else {
        common::skipped(
            "report rendering",
            "Chromium is not installed (apt-get install chromium); the HTML was not rendered",
        );
        return;
    };
    assert!(
        console.is_empty(),
        "console output while rendering: {console:?}"
    );
    assert!(
        std::fs::metadata(&shot)
            .map(|m| m.len() > 10_000)
            .unwrap_or(false),
        "no screenshot"
    );
    // The check itself can fail: a page with a script error is caught.
    let broken = dir.path().join("broken.html");
    std::fs::write(
        &broken,
        "<!DOCTYPE html><html><body><script>undefinedFunction();</script></body></html>",
    )
    .unwrap();
    let console = render(&broken, &dir.path().join("broken.png")).unwrap();
    assert!(!console.is_empty(), "a script error went unnoticed");
    let _: PathBuf = shot;
}

#[test]
fn odd_file_and_problem_names_stay_text_and_links_in_the_markdown() {
    // A file `a b?.json` gave links `](usage_a b?.svg)` that Markdown cut at
    // the space and a browser at the `?`, and a problem's name went into
    // report.md as raw HTML (`<script>` ran in a viewer).
    let dir = tempfile::tempdir().unwrap();
    let problems = dir.path().join("problems");
    std::fs::create_dir(&problems).unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("problems/tripod_sphere.json").unwrap())
            .unwrap();
    v["name"] =
        "<script>alert(1)</script> & [click](javascript:alert(2)) ![t](http://example.com/t.png) x\\]"
            .into();
    std::fs::write(problems.join("a b?.json"), v.to_string()).unwrap();
    // Line breaks in a name and a file name: they split a table row and
    // put a heading and a table of their own into the document.
    v["name"] = "two\n\n# Injected heading\n| a | b |\r\nlines".into();
    std::fs::write(problems.join("n\nl.json"), v.to_string()).unwrap();
    let out = dir.path().join("report");
    let md = report(&problems, &out, "1");
    assert!(!md.lines().any(|l| l.starts_with("# Injected")), "{md}");
    assert!(!md.lines().any(|l| l.starts_with("| a | b |")), "{md}");
    assert!(
        md.contains("# Injected heading"),
        "the name is still there: {md}"
    );
    assert!(!md.contains("<script"), "{md}");
    assert!(
        md.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp;"),
        "{md}"
    );
    // No link, image or code span forms from the name.
    assert!(!md.contains("[click]") && !md.contains("![t]"), "{md}");
    assert!(md.contains(r"\[click\](javascript:alert(2))"), "{md}");
    let decode = |s: &str| {
        let b = s.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'%' {
                out.push(u8::from_str_radix(&s[i + 1..i + 3], 16).unwrap());
                i += 3;
            } else {
                out.push(b[i]);
                i += 1;
            }
        }
        String::from_utf8(out).unwrap()
    };
    let links: Vec<String> = md
        .lines()
        .filter_map(|l| l.strip_prefix("!["))
        .filter_map(|l| l.rsplit("](").next())
        .map(|l| l.trim_end_matches(')').to_string())
        .collect();
    assert!(links.iter().any(|l| l == "usage_a%20b%3F.svg"), "{links:?}");
    for l in &links {
        assert!(!l.contains(' ') && !l.contains('?'), "{l}");
        assert!(out.join(decode(l)).is_file(), "{l}: no such figure");
    }
}
