//! LAS/LAZ read + bin throughput: `read_las_grid` streaming a file of 10^7 points (written by
//! the benchmark itself, point format 6, a 400 x 400 m survey in UTM coordinates) into a
//! 0.5 m grid: one pass over the points when the header's box starts at theirs, as it does for
//! `write_las`'s files; two for the ground-only filter. Reports points per second; the target
//! for uncompressed LAS is >= 20 M points/s. The LAZ file (the same points) shows what
//! decompression costs.
//!
//! `cargo bench --bench las_read` (needs ~0.5 GB in the temporary folder; the files are
//! removed at the end). `LAS_BENCH_POINTS=N` changes the point count.
//!
//! Besides criterion's wall-clock figures, each case is also timed by the CPU time of the
//! reading thread (Linux `/proc/thread-self/schedstat`), printed as "points per CPU second":
//! on a shared machine the wall clock counts the time other processes held the core, the CPU
//! time does not. Points are in random order over the survey (the worst case for the
//! binner's cache); `las_scan_order` reads the same points sorted into scan lines along x,
//! strip by strip along y, the order in which a sensor records them.

use std::hint::black_box;
use std::time::Instant;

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

/// The same points sorted into 2 m strips along y, each strip along x: scan lines.
fn scan_order(cloud: &PointCloud, classes: &[u8]) -> (PointCloud, Vec<u8>) {
    let mut order: Vec<usize> = (0..cloud.len()).collect();
    let p = cloud.points();
    let key = |i: usize| ((p[i][1] / 2.0).floor() as i64, p[i][0].to_bits());
    order.sort_unstable_by_key(|&i| key(i));
    let mut sorted = PointCloud::default();
    for &i in &order {
        sorted.push(p[i]);
    }
    (sorted, order.iter().map(|&i| classes[i]).collect())
}

/// CPU time of the calling thread so far, in seconds (0 where /proc does not say).
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Best of `runs` reads: (wall seconds, CPU seconds).
fn timed(runs: usize, mut read: impl FnMut()) -> (f64, f64) {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..runs {
        let (t0, c0) = (Instant::now(), thread_cpu_seconds());
        read();
        wall = wall.min(t0.elapsed().as_secs_f64());
        cpu = cpu.min(thread_cpu_seconds() - c0);
    }
    (wall, cpu)
}

fn bench(c: &mut Criterion) {
    let n = points();
    let dir = std::env::temp_dir().join(format!("roughplan-las-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let (cloud, classes) = survey(n);
    let las = dir.join("survey.las");
    let laz = dir.join("survey.laz");
    let scan = dir.join("survey-scan-order.las");
    let (sorted, sorted_classes) = scan_order(&cloud, &classes);
    let options = LasWriteOptions {
        classification: classes,
        ..Default::default()
    };
    write_las(&las, &cloud, &options).expect("write LAS");
    write_las(&laz, &cloud, &options).expect("write LAZ");
    drop(cloud);
    let sorted_options = LasWriteOptions {
        classification: sorted_classes,
        ..Default::default()
    };
    write_las(&scan, &sorted, &sorted_options).expect("write LAS");
    drop(sorted);
    let read = |path: &std::path::Path, filter: &LasFilter| {
        let (grid, info) =
            read_las_grid(path, filter, 0.5, Aggregation::Max, 1 << 24).expect("read");
        assert!(info.points_kept > 0);
        black_box(grid);
        info.point_passes
    };
    println!(
        "read + bin of {n} points into a 0.5 m grid, best of 3 (wall and CPU time of the thread):"
    );
    for (name, path, filter, runs) in [
        ("las", &las, LasFilter::all(), 3),
        ("las_scan_order", &scan, LasFilter::all(), 3),
        ("las_ground_only", &las, LasFilter::classes([2]), 3),
        ("laz", &laz, LasFilter::all(), 2),
    ] {
        let mut passes = 0;
        let (wall, cpu) = timed(runs, || passes = read(path, &filter));
        println!(
            "  {name:16} wall {wall:7.3} s = {:6.2} M points/s   CPU {cpu:7.3} s = {:6.2} M points per CPU second   ({passes} pass(es) over the points)",
            n as f64 / wall / 1e6,
            n as f64 / cpu / 1e6
        );
    }
    let mut group = c.benchmark_group("las_read_bin");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    // LAZ is in the table above only: ten criterion samples of it take minutes.
    for (name, path) in [("las", &las), ("las_scan_order", &scan)] {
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
