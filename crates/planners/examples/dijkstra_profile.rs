//! Profiling driver (not part of the library): full cost-to-come from a corner.
//! `dijkstra_profile [uniform|hills] [repeats] [side resolution]`: by default 1000² at 1 m from
//! node (0, 0); with a side and resolution given, from node (1, 1), as `benches/big_map.py`.
use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, cost_to_come};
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
