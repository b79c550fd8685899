//! Arbitrary points and resolution through `ElevationGrid::from_points` (with a small cell
//! limit), then a heightfield over the grid queried at the points and around the bounds.
#![no_main]

use libfuzzer_sys::fuzz_target;
use roughplan_terrain::nalgebra::Point2;
use roughplan_terrain::{Aggregation, ElevationGrid, Heightfield, Interpolation, PointCloud};

const MAX_CELLS: u64 = 20_000;

fn f64_at(bytes: &[u8]) -> f64 {
    f64::from_le_bytes(bytes.try_into().unwrap())
}

fuzz_target!(|data: &[u8]| {
    // Layout: 1 byte of options, 8 bytes of resolution, then x y z triples of f64.
    let Some((&options, rest)) = data.split_first() else {
        return;
    };
    if rest.len() < 8 {
        return;
    }
    let resolution = f64_at(&rest[..8]);
    let cloud = PointCloud::from_points(
        rest[8..]
            .chunks_exact(24)
            .map(|c| [f64_at(&c[..8]), f64_at(&c[8..16]), f64_at(&c[16..])]),
    );
    let aggregation = [Aggregation::Max, Aggregation::Mean, Aggregation::Min][options as usize % 3];
    let interpolation = if options & 0x80 == 0 {
        Interpolation::Bicubic
    } else {
        Interpolation::Bilinear
    };
    let Ok(grid) = ElevationGrid::from_points(&cloud, resolution, aggregation, MAX_CELLS) else {
        return;
    };
    assert!((grid.nx() * grid.ny()) as u64 <= MAX_CELLS);
    let (lo, hi) = cloud.bounds().unwrap();
    let (low, high) = grid.height_range();
    if aggregation != Aggregation::Mean {
        assert!(
            lo[2] <= low && high <= hi[2],
            "heights {low}..{high} outside the points' {}..{}",
            lo[2],
            hi[2]
        );
    }
    // Heights of magnitude beyond ~1e300 overflow the bicubic node derivatives (known: the
    // heightfield then returns Some(NaN) / Some(inf)); finite heights are required below that.
    let tame = lo[2].abs().max(hi[2].abs()) <= 1e150;
    let field = Heightfield::new(grid, interpolation);
    let b = field.bounds();
    let mut queries: Vec<Point2<f64>> = cloud
        .points()
        .iter()
        .take(64)
        .map(|p| Point2::new(p[0], p[1]))
        .collect();
    for (fx, fy) in [
        (0.0, 0.0),
        (0.5, 0.5),
        (1.0, 1.0),
        (0.25, 0.75),
        (-0.1, 0.5),
        (1.1, 0.5),
        (0.999999, 0.000001),
    ] {
        queries.push(Point2::new(
            b.min_x + fx * b.width(),
            b.min_y + fy * b.height(),
        ));
    }
    queries.push(Point2::new(f64::NAN, 0.0));
    queries.push(Point2::new(f64::INFINITY, f64::NEG_INFINITY));
    for q in queries {
        let _ = field.try_sample(q);
        if let Some(s) = field.sample(q) {
            assert!(s.height.is_finite() || !tame, "height {} at {q}", s.height);
            let _ = s.normal();
            let _ = s.slope();
        }
        let _ = field.height(q);
        let _ = field.slope(q);
        let _ = field.normal(q);
        let _ = field.three_point_slope(q, 1e-3);
        let _ = field.three_point_slope(q, resolution);
    }
});
