//! Profiling driver (not part of the library): Lazy Theta* and A* on a field of heights.
//! `theta_profile <heights.f64> <nx> <ny> <resolution> <ox> <oy> <sx> <sy> <gx> <gy> [repeats] [theta|astar|both]`
//! The heights are `nx * ny` little-endian f64 values, row by row (NaN for unknown nodes),
//! e.g. a terrain's `heights` array written with numpy's `tofile`.
use nalgebra::Point2;
use roughplan_planners::{Distance, Limits, MetricKind, astar, theta_star};
use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 11 {
        eprintln!(
            "usage: theta_profile <heights.f64> <nx> <ny> <resolution> <ox> <oy> <sx> <sy> <gx> <gy> [repeats] [theta|astar|both]"
        );
        std::process::exit(2);
    }
    let num = |i: usize| -> f64 { args[i].parse().expect("a number") };
    let bytes = std::fs::read(&args[1]).expect("the heights file");
    let h: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let (nx, ny) = (num(2) as usize, num(3) as usize);
    let grid = ElevationGrid::from_heights(h, nx, ny, num(4), [num(5), num(6)]).unwrap();
    let field = Heightfield::new(grid, Interpolation::Bicubic);
    let (s, g) = (Point2::new(num(7), num(8)), Point2::new(num(9), num(10)));
    let reps: usize = args.get(11).and_then(|s| s.parse().ok()).unwrap_or(1);
    let which = args.get(12).map(String::as_str).unwrap_or("both");
    let limits = Limits::none();
    // The distance metric as the Python bindings pass it.
    let metric = MetricKind::Distance(Distance);
    for name in ["astar", "theta"] {
        if which != "both" && which != name {
            continue;
        }
        let mut times = Vec::new();
        for _ in 0..reps {
            let t = std::time::Instant::now();
            let r = if name == "theta" {
                theta_star(&field, (s, g), &metric, &limits).unwrap()
            } else {
                astar(&field, (s, g), &metric, &limits).unwrap()
            };
            times.push(t.elapsed().as_secs_f64());
            if times.len() == 1 {
                let mut hsh = 0xcbf29ce484222325u64;
                for p in &r.path {
                    for c in [p.x, p.y, p.z] {
                        hsh = (hsh ^ c.to_bits()).wrapping_mul(0x100000001b3);
                    }
                }
                println!(
                    "{name}: cost {:.12} bits {:016x} expanded {} vertices {} path {hsh:016x}",
                    r.cost,
                    r.cost.to_bits(),
                    r.nodes_expanded,
                    r.path.len()
                );
            }
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{name}: median {:.6} s, best {:.6} s over {reps}",
            times[reps / 2],
            times[0]
        );
    }
}
