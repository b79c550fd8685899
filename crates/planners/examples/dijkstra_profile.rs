//! Profiling driver (not part of the library): full cost-to-come from a corner.
//! `dijkstra_profile [uniform|hills] [repeats] [side, default 1000] [resolution, default 1]`
use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, cost_to_come};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation, SyntheticKind, synthetic};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map(String::as_str).unwrap_or("uniform");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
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
    let mut times = Vec::new();
    for _ in 0..reps {
        let t = std::time::Instant::now();
        let cf = cost_to_come(&field, Point2::new(res, res), &Distance, &Limits::none()).unwrap();
        times.push(t.elapsed().as_secs_f64());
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
    times.sort_by(f64::total_cmp);
    let per_s = |t: f64| (n * n) as f64 / t / 1e6;
    println!(
        "median {:.4} s ({:.2} M nodes/s), best {:.4} s ({:.2} M nodes/s) over {reps}",
        times[reps / 2],
        per_s(times[reps / 2]),
        times[0],
        per_s(times[0])
    );
}
