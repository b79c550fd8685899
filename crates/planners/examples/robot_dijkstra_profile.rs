//! Profiling driver (not part of the library): Dijkstra corner to corner on 1024² Hills at
//! 0.1 m (seed 1; start and goal 1 m inside the corners), without limits and with the default
//! robot's limits, on a fresh field each run; prints the process's CPU time (all threads) and
//! the wall time per search and a checksum of each path.
//!
//!     cargo run --release -p roughplan-planners --example robot_dijkstra_profile [REPEATS] [robot|none]
//!
//! (The second argument runs only that search, e.g. for instruction counts.)
use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, dijkstra};
use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let reps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let only = args.get(2).map(String::as_str);
    let side = 102.3;
    // The synthetic terrain is centred on the origin.
    let (start, goal) = (
        Point2::new(1.0 - side / 2.0, 1.0 - side / 2.0),
        Point2::new(side / 2.0 - 1.0, side / 2.0 - 1.0),
    );
    let robot = Limits::none()
        .with_robot(Robot::default())
        .expect("the default robot is valid");
    for (name, limits) in [("none", Limits::none()), ("robot", robot)] {
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let (mut cpu, mut wall) = (Vec::new(), Vec::new());
        for rep in 0..reps {
            let grid = synthetic(SyntheticKind::Hills, [side, side], 0.1, 1).expect("a valid size");
            let field = Heightfield::new(grid, Interpolation::Bicubic);
            let (c, t) = (cpu_seconds(), std::time::Instant::now());
            let r = dijkstra(&field, (start, goal), &Distance, &limits).expect("a valid query");
            wall.push(t.elapsed().as_secs_f64());
            cpu.push(cpu_seconds() - c);
            if rep == 0 {
                let mut h = 0xcbf29ce484222325u64;
                for p in &r.path {
                    for v in [p.x, p.y, p.z] {
                        h = (h ^ v.to_bits()).wrapping_mul(0x100000001b3);
                    }
                }
                println!(
                    "{name}: found {} cost {:.17e} {} points, expanded {}, path checksum {h:016x}",
                    r.found,
                    r.cost,
                    r.path.len(),
                    r.nodes_expanded
                );
            }
        }
        let mut sorted = cpu.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "{name}: cpu s per search {cpu:.3?} (median {:.3}, least {:.3}), wall s {wall:.3?}",
            sorted[reps / 2],
            sorted[0]
        );
    }
}

/// The process's CPU time, seconds (user + system, all threads; Linux /proc/self/stat).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(rest) = s.rsplit(')').next() else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 (utime, stime) are 11 and 12 after the command; 100 ticks per second.
    (ticks(11) + ticks(12)) / 100.0
}
