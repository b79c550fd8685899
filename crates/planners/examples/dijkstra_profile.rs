//! Profiling driver (not part of the library): full cost-to-come from a corner.
//! `dijkstra_profile [uniform|hills] [repeats] [side resolution] [field|both]`: by default
//! 1000² at 1 m from node (0, 0); with a side and resolution given, from node (1, 1), as
//! `benches/big_map.py`. `both` alternates the cost field alone on fresh memory
//! (`cost_to_come_costs_with`) and written into one reused buffer (`cost_to_come_costs_into`),
//! with each search's system time and minor faults: the difference is the first touch of the
//! fresh field's memory.
use nalgebra::Point2;
use roughplan_planners::{
    Distance, Limits, SearchConfig, cost_to_come, cost_to_come_costs_into, cost_to_come_costs_with,
};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation, SyntheticKind, synthetic};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("uniform");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let sized = args.len() > 3;
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let res: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let grid = if kind == "uniform" {
        let mut s = 7u64;
        let h: Vec<f64> = (0..n * n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        ElevationGrid::from_heights(h, n, n, res, [0.0, 0.0]).unwrap()
    } else {
        synthetic(
            SyntheticKind::Hills,
            [(n - 1) as f64 * res, (n - 1) as f64 * res],
            res,
            1,
        )
        .unwrap()
    };
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let start = if sized {
        Point2::new(res, res)
    } else {
        Point2::new(0.0, 0.0)
    };
    if args.get(5).map(String::as_str) == Some("both") {
        fresh_against_into(&field, start, reps, n);
        return;
    }
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..reps {
        let c = cpu_seconds();
        let t = std::time::Instant::now();
        let cf = cost_to_come(&field, start, &Distance, &Limits::none()).unwrap();
        times.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
        if times.len() == 1 {
            let mut h = 0xcbf29ce484222325u64;
            for (c, p) in cf.costs().iter().zip(cf.parents()) {
                h = (h ^ c.to_bits()).wrapping_mul(0x100000001b3);
                h = (h ^ *p as u64).wrapping_mul(0x100000001b3);
            }
            println!(
                "{kind} {n}^2: expanded {} checksum {h:016x}",
                cf.nodes_expanded
            );
        }
    }
    println!("cpu s per search: {cpu:.3?}, wall s: {times:.3?}");
    times.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    println!(
        "median cpu {:.4} s, least cpu {:.4} s",
        cpu[reps / 2],
        cpu[0]
    );
    let per_s = |t: f64| (n * n) as f64 / t / 1e6;
    println!(
        "median {:.4} s ({:.2} M nodes/s), best {:.4} s ({:.2} M nodes/s) over {reps}",
        times[reps / 2],
        per_s(times[reps / 2]),
        times[0],
        per_s(times[0])
    );
}

/// The calling thread's time on a CPU (Linux: the first field of /proc/thread-self/schedstat,
/// in nanoseconds; 0 elsewhere): under load, the wall time is mostly waiting for a core.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Alternates fresh fields and one reused buffer, `reps` of each; prints wall, CPU and system
/// seconds and minor faults per search, then the medians.
fn fresh_against_into(field: &Heightfield, start: Point2<f64>, reps: usize, n: usize) {
    let config = SearchConfig::default();
    let limits = Limits::none();
    // On 2 MiB pages as the search's own fresh costs, and touched before the first search.
    let mut buf = roughplan_terrain::mem::filled_vec(n * n, 0.0);
    let (mut fresh, mut into) = (Vec::new(), Vec::new());
    for i in 0..2 * reps {
        let reuse = i % 2 == 1;
        let (c, s0, f0, t) = (
            cpu_seconds(),
            sys_seconds(),
            minor_faults(),
            std::time::Instant::now(),
        );
        if reuse {
            cost_to_come_costs_into(field, start, &Distance, &limits, &config, &mut buf).unwrap();
        } else {
            let costs = cost_to_come_costs_with(field, start, &Distance, &limits, &config).unwrap();
            std::hint::black_box(&costs);
        }
        let wall = t.elapsed().as_secs_f64();
        let (cpu, sys, faults) = (cpu_seconds() - c, sys_seconds() - s0, minor_faults() - f0);
        let kind = if reuse { "into" } else { "fresh" };
        println!(
            "{kind:>5}: {wall:.3} s wall, {cpu:.3} s CPU ({sys:.3} s system), {faults} minor faults"
        );
        if reuse { &mut into } else { &mut fresh }.push((wall, cpu));
    }
    let med = |v: &mut Vec<(f64, f64)>, pick: fn(&(f64, f64)) -> f64| {
        let mut x: Vec<f64> = v.iter().map(pick).collect();
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    };
    for (kind, v) in [("fresh", &mut fresh), ("into", &mut into)] {
        let (w, c) = (med(v, |p| p.0), med(v, |p| p.1));
        let per_s = (n * n) as f64 / 1e6;
        println!(
            "{kind:>5} median: {w:.3} s wall ({:.2} M nodes/s), {c:.3} s CPU ({:.2} M nodes/s)",
            per_s / w,
            per_s / c
        );
    }
}

/// The calling thread's system time (Linux: field 15 of /proc/thread-self/stat, in clock
/// ticks, taken as 100 per second; 0 elsewhere).
fn sys_seconds() -> f64 {
    thread_stat(12).map_or(0.0, |t| t as f64 / 100.0)
}

/// The calling thread's minor page faults (field 10 of /proc/thread-self/stat; 0 elsewhere).
fn minor_faults() -> u64 {
    thread_stat(7).unwrap_or(0)
}

/// Field `i` after the command name's closing parenthesis of /proc/thread-self/stat (0: the
/// state, field 3).
fn thread_stat(i: usize) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    s.rsplit_once(')')?
        .1
        .split_whitespace()
        .nth(i)?
        .parse()
        .ok()
}
