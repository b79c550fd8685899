//! LAS/LAZ read + bin throughput: `read_las_grid` streaming a file of 10^7 points (written by
//! the benchmark itself, point format 6, a 400 x 400 m survey in UTM coordinates) into a
//! 0.5 m grid. Reports points per second; the target for uncompressed LAS is >= 20 M points/s.
//! The LAZ file (the same points) shows what decompression costs.
//!
//! `cargo bench --bench las_read` (needs ~0.5 GB in the temporary folder; the files are
//! removed at the end). `LAS_BENCH_POINTS=N` changes the point count.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use roughplan::terrain::io::{LasFilter, LasWriteOptions, read_las_grid, write_las};
use roughplan::terrain::{Aggregation, PointCloud};

fn points() -> usize {
    std::env::var("LAS_BENCH_POINTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000_000)
}

fn survey(n: usize) -> (PointCloud, Vec<u8>) {
    let mut rng = Pcg64::seed_from_u64(14);
    let mut cloud = PointCloud::default();
    let mut classes = Vec::with_capacity(n);
    for _ in 0..n {
        let (x, y): (f64, f64) = (rng.random_range(0.0..400.0), rng.random_range(0.0..400.0));
        let z = 5.0 * (0.02 * x).sin() + 3.0 * (0.03 * y).cos();
        cloud.push([512_000.0 + x, 7_100_000.0 + y, z]);
        classes.push(if rng.random_range(0..4) == 0 { 5 } else { 2 });
    }
    (cloud, classes)
}

fn bench(c: &mut Criterion) {
    let n = points();
    let dir = std::env::temp_dir().join(format!("roughplan-las-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let (cloud, classes) = survey(n);
    let options = LasWriteOptions {
        classification: classes,
        ..Default::default()
    };
    let las = dir.join("survey.las");
    let laz = dir.join("survey.laz");
    write_las(&las, &cloud, &options).expect("write LAS");
    write_las(&laz, &cloud, &options).expect("write LAZ");
    drop(cloud);
    let mut group = c.benchmark_group("las_read_bin");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    for (name, path) in [("las", &las), ("laz", &laz)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let (grid, info) =
                    read_las_grid(path, &LasFilter::all(), 0.5, Aggregation::Max, 1 << 24)
                        .expect("read");
                assert_eq!(info.points_kept, n as u64);
                black_box(grid)
            })
        });
    }
    group.bench_function("las_ground_only", |b| {
        b.iter(|| {
            black_box(
                read_las_grid(
                    &las,
                    &LasFilter::classes([2]),
                    0.5,
                    Aggregation::Max,
                    1 << 24,
                )
                .expect("read"),
            )
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
