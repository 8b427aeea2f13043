//! The `screwgrasp` command line (its commands land with the CLI issue).

fn main() {
    eprintln!(
        "usage: screwgrasp <command> [args]  (commands: solve, analyze, locate, batch, bench, validate)"
    );
    std::process::exit(2);
}
