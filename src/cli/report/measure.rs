//! What the report measures: the machine, each problem, scaling with the
//! number of contacts, the screw path against the general one, and
//! repeated solves. Timing is `bench`'s [`time_runs`] throughout.

use screwgrasp::allocate::bench_support::solve_baseline;
use screwgrasp::allocate::{
    Allocation, EngineChoice, PathChoice, ReusableAllocator, Settings, Task, allocate,
};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Grasp, Real, Vector3, Wrench};

use super::super::bench::time_runs;

/// The machine and build.
pub struct Machine {
    pub cpu: String,
    pub cores: usize,
    pub version: &'static str,
    pub date: String,
}

/// The clarabel release this build links (kept equal to `Cargo.lock` by a test).
pub const CLARABEL_VERSION: &str = "0.11.1";

/// Days since 1970-01-01 to a civil (year, month, day), proleptic Gregorian.
fn civil(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let (y, m, d) = civil(secs.div_euclid(86_400));
    let t = secs.rem_euclid(86_400);
    Machine {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        version: env!("CARGO_PKG_VERSION"),
        date: format!(
            "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
            t / 3600,
            (t / 60) % 60
        ),
    }
}

/// Seeded feasible grasps of `n` point contacts on a 5 cm sphere (μ 0.4 to
/// 0.8, a 10 N load), the benches' problem set.
pub fn grasps(n: usize, count: usize, need_screw: bool) -> Vec<(Grasp, Wrench)> {
    let spec = RandomSpec {
        contacts: n,
        shape: ShapeKind::Sphere,
        models: ModelMix::Point,
        friction: (0.4, 0.8),
        ..RandomSpec::default()
    };
    let mut out = Vec::with_capacity(count);
    let mut seed = 1000 * n as u64;
    while out.len() < count && seed < 1000 * n as u64 + 100_000 {
        seed += 1;
        let Ok(p) = random_problem(&spec, seed) else {
            break;
        };
        let ok = |path| {
            let s = Settings::default().with_path(path);
            allocate(&p.grasp, &p.external, &Task::default(), &s).is_ok_and(|a| a.is_optimal())
        };
        if ok(PathChoice::General) && (!need_screw || ok(PathChoice::Screw)) {
            out.push((p.grasp, p.external));
        }
    }
    out
}

fn median(mut v: Vec<Real>) -> Real {
    v.sort_by(Real::total_cmp);
    let n = v.len();
    if n == 0 {
        Real::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One scaling point: median over grasps of each grasp's median time (s),
/// the general path with each engine choice and the plain baseline.
pub struct ScalePoint {
    pub contacts: usize,
    pub general: Real,
    pub general_clarabel: Real,
    pub baseline: Real,
}

pub fn scaling_point(n: usize, count: usize, repeat: u32) -> ScalePoint {
    let gs = grasps(n, count, false);
    let task = Task::default();
    let time = |engine: EngineChoice| {
        let s = Settings::default()
            .with_path(PathChoice::General)
            .with_engine(engine);
        median(
            gs.iter()
                .map(|(grasp, w)| time_runs(repeat, || allocate(grasp, w, &task, &s)).0)
                .collect(),
        )
    };
    let b = gs
        .iter()
        .map(|(grasp, w)| time_runs(repeat, || solve_baseline(grasp, w)).0)
        .collect();
    ScalePoint {
        contacts: n,
        general: time(EngineChoice::Auto),
        general_clarabel: time(EngineChoice::Clarabel),
        baseline: median(b),
    }
}

/// The least-squares slope of log(time) against log(contacts).
pub fn slope(points: &[(Real, Real)]) -> Real {
    let logs: Vec<(Real, Real)> = points.iter().map(|(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as Real;
    let (mx, my) = logs
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxy, sxx) = logs.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2))
    });
    sxy / sxx
}

/// The screw path against the general one on one three-contact grasp.
pub struct PathPair {
    pub ratio: Real,
    pub objective_difference: Real,
}

pub fn path_pairs(count: usize, repeat: u32) -> Vec<PathPair> {
    grasps(3, count, true)
        .iter()
        .filter_map(|(grasp, w)| {
            let run = |path| {
                let s = Settings::default().with_path(path);
                time_runs(repeat, || allocate(grasp, w, &Task::default(), &s))
            };
            let (ts, _, s) = run(PathChoice::Screw);
            let (tg, _, g) = run(PathChoice::General);
            let (s, g): (Allocation, Allocation) = (s.ok()?, g.ok()?);
            let (os, og) = (s.objective_value()?, g.objective_value()?);
            Some(PathPair {
                ratio: ts / tg,
                objective_difference: (os - og).abs() / og.abs(),
            })
        })
        .collect()
}

/// A control loop's cycle, reusable allocator against fresh solves (s).
pub struct ReusePoint {
    pub contacts: usize,
    pub reusable: Real,
    pub fresh: Real,
}

pub fn reuse_point(n: usize, count: usize, repeat: u32) -> ReusePoint {
    let gs = grasps(n, count, false);
    let settings = Settings::default();
    let task = Task::default();
    let mut reuse = Vec::new();
    let mut fresh = Vec::new();
    for (grasp, w) in &gs {
        // A slowly turning extra load: the controller's input.
        let loads: Vec<Wrench> = (0..16)
            .map(|k| {
                let a = k as Real * 0.2;
                *w + Wrench::new(Vector3::new(a.cos(), a.sin(), 0.0) * 0.5, Vector3::zeros())
            })
            .collect();
        let Ok(mut r) = ReusableAllocator::new(grasp.clone(), task, settings) else {
            continue;
        };
        let mut k = 0;
        reuse.push(
            time_runs(repeat, || {
                k = (k + 1) % loads.len();
                r.solve(&loads[k])
            })
            .0,
        );
        fresh.push(
            time_runs(repeat, || {
                k = (k + 1) % loads.len();
                allocate(grasp, &loads[k], &task, &settings)
            })
            .0,
        );
    }
    ReusePoint {
        contacts: n,
        reusable: median(reuse),
        fresh: median(fresh),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil(0), (1970, 1, 1));
        assert_eq!(civil(20_436), (2025, 12, 14));
        assert_eq!(civil(-1), (1969, 12, 31));
        assert_eq!(civil(11_016), (2000, 2, 29));
    }

    #[test]
    fn the_clarabel_version_is_the_locked_one() {
        let lock =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock")).unwrap();
        assert!(lock.contains(&format!(
            "name = \"clarabel\"\nversion = \"{CLARABEL_VERSION}\""
        )));
    }

    #[test]
    fn slopes_of_power_laws() {
        let pts: Vec<(Real, Real)> = [3.0, 8.0, 64.0]
            .iter()
            .map(|n: &Real| (*n, 2.0 * n.powf(1.3)))
            .collect();
        assert!((slope(&pts) - 1.3).abs() < 1e-12);
    }
}
