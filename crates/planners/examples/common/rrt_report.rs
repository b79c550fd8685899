//! What the RRT* profiling drivers print of a run: its cost, node count, path length and a
//! checksum of the bits of the path and (when kept) of the whole tree's vertices, parents and
//! costs; and the median time of the runs.

use roughplan_planners::RrtStarResult;

/// Prints `seed N: cost ... nodes ... path ... checksum ...` for the run `r`.
pub fn print_run(seed: u64, r: &RrtStarResult) {
    let mix = |h: u64, v: u64| h.rotate_left(7) ^ v;
    let mut sum = r.path.iter().fold(0u64, |h, p| {
        [p.x, p.y, p.z].iter().fold(h, |h, v| mix(h, v.to_bits()))
    });
    if let Some(t) = &r.tree {
        for ((p, parent), c) in t.vertices.iter().zip(&t.parents).zip(&t.costs) {
            for v in [p.x, p.y, p.z, *c] {
                sum = mix(sum, v.to_bits());
            }
            sum = mix(sum, parent.map_or(u64::MAX, u64::from));
        }
    }
    println!(
        "seed {seed}: cost {:.17} nodes {} path {} checksum {sum:016x}",
        r.cost,
        r.nodes,
        r.path.len()
    );
}

/// Prints the median of `times` (seconds) in milliseconds.
pub fn print_median(mut times: Vec<f64>) {
    times.sort_by(f64::total_cmp);
    println!(
        "median {:.3} ms of {} runs",
        1e3 * times[times.len() / 2],
        times.len()
    );
}
