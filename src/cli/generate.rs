//! `screwgrasp generate`: seeded random problems, for batch runs and benchmarks.

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

use clap::ValueEnum;
use screwgrasp::allocate::Task;
use screwgrasp::problem::Problem;
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};

use super::{Exit, Failure, ObjectiveArg, shown};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ShapeArg {
    Sphere,
    Ellipsoid,
    Box,
    Cylinder,
    /// A different shape for each problem, in turn.
    Mixed,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ModelsArg {
    Point,
    Soft,
    Frictionless,
    Mixed,
}

/// Generate seeded random problems: contacts on an object's surface with
/// inward normals, a random load. The same seed gives the same problems on
/// every machine. OUT ending in `.jsonl` gets one problem per line; any
/// other OUT is a directory that gets one file per problem.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  screwgrasp generate --count 10000 --contacts 4 grasps.jsonl\n  screwgrasp generate --count 100 --contacts 8 --models mixed --shape mixed random/"
)]
pub struct Args {
    /// Where to write: a .jsonl file, or a directory.
    out: PathBuf,
    /// How many problems.
    #[arg(long, default_value_t = 100)]
    count: u64,
    /// Contacts per problem.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    contacts: u64,
    /// The object.
    #[arg(long, value_enum, default_value = "sphere")]
    shape: ShapeArg,
    /// The contact models.
    #[arg(long, value_enum, default_value = "point")]
    models: ModelsArg,
    /// Draw normal-force bounds too.
    #[arg(long)]
    bounds: bool,
    /// The objective written into each problem.
    #[arg(long, value_enum, default_value = "min_normal_sum")]
    objective: ObjectiveArg,
    /// The first seed; problem k uses seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let models = match args.models {
        ModelsArg::Point => ModelMix::Point,
        ModelsArg::Soft => ModelMix::Soft,
        ModelsArg::Frictionless => ModelMix::Frictionless,
        ModelsArg::Mixed => ModelMix::Mixed,
    };
    // Creating OUT can fail for the caller's reasons (no such directory, a
    // file in the way: exit 2); writing into it for the machine's (a full
    // disk: exit 1), as for every command.
    let out_err =
        |e: std::io::Error| Failure::Input(format!("{}: cannot write: {e}", shown(&args.out)));
    let write_err =
        |e: std::io::Error| Failure::Internal(format!("{}: cannot write: {e}", shown(&args.out)));
    let jsonl = args.out.extension().is_some_and(|x| x == "jsonl");
    let mut sink = if jsonl {
        Some(std::io::BufWriter::new(
            File::create(&args.out).map_err(out_err)?,
        ))
    } else {
        std::fs::create_dir_all(&args.out).map_err(out_err)?;
        refuse_leftovers(&args.out, args.count)?;
        None
    };
    for k in 0..args.count {
        let shape = match args.shape {
            ShapeArg::Sphere => ShapeKind::Sphere,
            ShapeArg::Ellipsoid => ShapeKind::Ellipsoid,
            ShapeArg::Box => ShapeKind::Box,
            ShapeArg::Cylinder => ShapeKind::Cylinder,
            ShapeArg::Mixed => ShapeKind::ALL[(k % 4) as usize],
        };
        let spec = RandomSpec {
            contacts: args.contacts as usize,
            shape,
            models,
            bounds: args.bounds,
            ..RandomSpec::default()
        };
        let seed = args.seed.wrapping_add(k);
        let p =
            random_problem(&spec, seed).map_err(|e| Failure::Input(format!("generate: {e}")))?;
        let problem = Problem {
            // The shape named: with `--shape mixed` it is problem k's, not
            // what `--seed {seed}` alone would draw.
            name: Some(format!(
                "random {} contacts on a {}, seed {seed}",
                args.contacts,
                shape.name()
            )),
            grasp: p.grasp,
            external: p.external,
            task: Task::new(args.objective.into()),
            object: Some(p.shape),
            disturbance: None,
        };
        let json = problem.to_json();
        match &mut sink {
            Some(w) => writeln!(w, "{json}").map_err(write_err)?,
            None => {
                let path = args.out.join(format!("problem_{k:06}.json"));
                let text = serde_json::to_string_pretty(&json)
                    .map_err(|e| Failure::Internal(e.to_string()))?;
                std::fs::write(&path, text + "\n").map_err(write_err)?;
            }
        }
    }
    if let Some(mut w) = sink {
        w.flush().map_err(write_err)?;
    }
    Ok(Exit::Done)
}

/// Refuses a directory that holds generated problems beyond the `count`
/// this run writes (`problem_k.json` with `k ≥ count`): they would be
/// left beside this run's and batched with them as if one set. The ones
/// below `count` are written over.
fn refuse_leftovers(dir: &std::path::Path, count: u64) -> Result<(), Failure> {
    let index = |name: &str| -> Option<u64> {
        let digits = name.strip_prefix("problem_")?.strip_suffix(".json")?;
        // `{k:06}`: six digits at least.
        (digits.len() >= 6 && digits.bytes().all(|b| b.is_ascii_digit()))
            .then(|| digits.parse().ok())
            .flatten()
    };
    let mut left: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| Failure::Input(format!("{}: {e}", shown(dir))))?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str().map(String::from))
        .filter(|name| index(name).is_some_and(|k| k >= count))
        .collect();
    left.sort();
    match left.first() {
        None => Ok(()),
        Some(first) => Err(Failure::Input(format!(
            "{}: holds {first}{} from an earlier run, beyond the {count} this run writes; they would be batched with these (remove them, or choose another directory)",
            shown(dir),
            if left.len() > 1 {
                format!(" and {} more", left.len() - 1)
            } else {
                String::new()
            }
        ))),
    }
}
