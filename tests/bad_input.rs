//! The bad-input catalogue of the README, from Rust: every case gives a clear error naming the
//! value and what was expected (or, where documented, a defined result), never a panic.

use std::path::PathBuf;

use roughplan::planners::{
    Batch, Combined, Distance, Limits, PlanError, RrtStarConfig, astar, dijkstra, evaluate,
    rrt_star, rrt_star_batch,
};
use roughplan::terrain::nalgebra::Point2;
use roughplan::terrain::{
    Aggregation, DEFAULT_MAX_CELLS, ElevationGrid, Heightfield, Interpolation, MAX_THREADS,
    PointCloud, SyntheticKind, TerrainError, Threads, read_point_cloud, synthetic,
};

fn temp(name: &str, contents: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roughplan-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

fn grid(cloud: &PointCloud) -> Result<ElevationGrid, TerrainError> {
    ElevationGrid::from_points(cloud, 0.1, Aggregation::Max, DEFAULT_MAX_CELLS)
}

fn flat(n: usize) -> Heightfield {
    Heightfield::new(
        synthetic(SyntheticKind::Flat, [n as f64, n as f64], 0.5, 0).unwrap(),
        Interpolation::Bicubic,
    )
}

// ---- point clouds

#[test]
fn empty_and_single_point_and_collinear_clouds_are_not_enough() {
    let one = PointCloud::from_points([[1.0, 2.0, 3.0]]);
    let line = PointCloud::from_points((0..50).map(|i| [i as f64 * 0.3, 2.0, 0.0]));
    for (cloud, what) in [
        (PointCloud::default(), "empty"),
        (one, "1 point"),
        (line, "span"),
    ] {
        match grid(&cloud) {
            Err(TerrainError::NotEnoughPoints { message }) => {
                assert!(message.contains(what), "{message}")
            }
            other => panic!("{what}: {other:?}"),
        }
    }
}

#[test]
fn non_finite_points_are_dropped_and_counted() {
    let cloud = PointCloud::from_points([
        [0.0, 0.0, 1.0],
        [f64::NAN, 0.0, 1.0],
        [1.0, f64::INFINITY, 1.0],
        [1.0, 1.0, f64::NEG_INFINITY],
        [1.0, 1.0, 2.0],
    ]);
    assert_eq!((cloud.len(), cloud.dropped_non_finite()), (2, 3));
    let all_bad = PointCloud::from_points([[f64::NAN, 0.0, 0.0]]);
    match grid(&all_bad) {
        Err(TerrainError::NotEnoughPoints { message }) => {
            assert!(message.contains("1 dropped"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn duplicate_points_are_aggregated() {
    let cloud = PointCloud::from_points([
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 5.0],
        [1.0, 1.0, 0.0],
    ]);
    let g = ElevationGrid::from_points(&cloud, 1.0, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap();
    assert_eq!(g.height_at_node(0, 0), Some(5.0));
    let g = ElevationGrid::from_points(&cloud, 1.0, Aggregation::Mean, DEFAULT_MAX_CELLS).unwrap();
    assert_eq!(g.height_at_node(0, 0), Some(7.0 / 3.0));
}

#[test]
fn absurd_extents_are_refused_before_allocating_with_the_size() {
    let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1e7, 1e7, 0.0]]);
    match grid(&cloud) {
        Err(e @ TerrainError::GridTooLarge { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("bytes") && msg.contains("coarser"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    // Beyond every integer type: the size is said, not saturated.
    let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1e300, 1e300, 0.0]]);
    let msg = grid(&cloud).unwrap_err().to_string();
    assert!(
        msg.contains("1e+301 x 1e+301 cells (more than 2^64 bytes)"),
        "{msg}"
    );
    assert!(!msg.contains("18446744073709551615"), "{msg}");
    // Exact while it fits in 64 bits.
    let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1e5, 1e5, 0.0]]);
    let msg = grid(&cloud).unwrap_err().to_string();
    assert!(
        msg.contains("1000001 x 1000001 cells (8000016000008 bytes)"),
        "{msg}"
    );
    // And what planning on it would take, at the measured bytes per node.
    assert!(
        msg.contains(
            "of heights, 45000090000045 bytes with its heightfield and a search (45 bytes a node)"
        ),
        "{msg}"
    );
}

// ---- grids

#[test]
fn bad_resolutions_are_named() {
    let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]);
    for r in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let e =
            ElevationGrid::from_points(&cloud, r, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap_err();
        assert!(
            matches!(
                e,
                TerrainError::InvalidParameter {
                    name: "resolution",
                    ..
                }
            ),
            "{e}"
        );
    }
    // So small that the grid exceeds the memory guard.
    let e =
        ElevationGrid::from_points(&cloud, 1e-5, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap_err();
    assert!(matches!(e, TerrainError::GridTooLarge { .. }), "{e}");
}

#[test]
fn all_unknown_and_one_row_grids_are_rejected_and_nan_means_unknown() {
    assert_eq!(
        ElevationGrid::from_heights(vec![f64::NAN; 9], 3, 3, 1.0, [0.0, 0.0]),
        Err(TerrainError::AllUnknown { nx: 3, ny: 3 })
    );
    let e = ElevationGrid::from_heights(vec![0.0; 5], 5, 1, 1.0, [0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("at least 2 x 2"), "{e}");
    let mut h = vec![0.0; 9];
    h[4] = f64::NAN;
    let g = ElevationGrid::from_heights(h, 3, 3, 1.0, [0.0, 0.0]).unwrap();
    assert_eq!(g.height_at_node(1, 1), None);
    assert_eq!(g.known_count(), 8);
}

// ---- files

#[test]
fn missing_and_malformed_files_name_the_file_and_the_place() {
    let missing = read_point_cloud("no/such/cloud.pcd").unwrap_err();
    assert!(matches!(missing, TerrainError::Io { .. }), "{missing}");
    assert!(missing.to_string().contains("no/such/cloud.pcd"));

    let header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n";
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.pcd", Vec::new()),
        ("truncated-header.pcd", b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4".to_vec()),
        ("truncated-body.pcd", format!("{header}DATA ascii\n0 0 0\n1 1 1\n").into_bytes()),
        ("wrong-field-count.pcd", format!("{header}DATA ascii\n0 0 0\n1 1\n2 2 2\n").into_bytes()),
        ("short-binary.pcd", [format!("{header}DATA binary\n").as_bytes(), &[0u8; 20]].concat()),
        (
            "ply-without-z.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n".to_vec(),
        ),
        ("bad-number.xyz", b"0 0 0\n1 one 1\n".to_vec()),
        ("empty.ply", Vec::new()),
    ];
    for (name, bytes) in cases {
        let path = temp(name, &bytes);
        match read_point_cloud(&path) {
            Err(TerrainError::Parse {
                path: p,
                location,
                message,
            }) => {
                assert_eq!(p, path);
                assert!(
                    !location.is_empty() && !message.is_empty(),
                    "{name}: {location}: {message}"
                );
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    let weird = temp("cloud.las", b"LASF");
    assert!(matches!(
        read_point_cloud(&weird),
        Err(TerrainError::Parse { .. })
    ));
    let weird = temp("cloud.e57", b"ASTM-E57");
    assert!(matches!(
        read_point_cloud(&weird),
        Err(TerrainError::UnsupportedFormat { .. })
    ));
}

#[test]
fn unsupported_pcd_data_encodings_are_named() {
    let text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA zstd\n";
    let e = read_point_cloud(temp("zstd.pcd", text.as_bytes())).unwrap_err();
    assert!(e.to_string().contains("zstd"), "{e}");
}

// ---- queries

#[test]
fn endpoints_outside_unknown_on_obstacles_or_too_steep_are_named() {
    let field = flat(10);
    let (good, far) = (Point2::new(1.0, 1.0), Point2::new(8.0, 8.0));
    let e = dijkstra(
        &field,
        (Point2::new(-1.0, 1.0), far),
        &Distance,
        &Limits::none(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, PlanError::InvalidEndpoint { which: "start", .. })
            && e.to_string().contains("outside")
    );
    let mut h = field.grid().heights().to_vec();
    h[field.grid().index(16, 16)] = f64::NAN;
    let holed = Heightfield::new(
        ElevationGrid::from_heights(h, field.grid().nx(), field.grid().ny(), 0.5, [0.0, 0.0])
            .unwrap(),
        Interpolation::Bicubic,
    );
    let e = astar(&holed, (good, far), &Distance, &Limits::none()).unwrap_err();
    assert!(
        matches!(&e, PlanError::InvalidEndpoint { which: "goal", .. })
            && e.to_string().contains("unknown")
    );
    let zone = vec![
        Point2::new(7.0, 7.0),
        Point2::new(9.0, 7.0),
        Point2::new(9.0, 9.0),
        Point2::new(7.0, 9.0),
    ];
    let limits = Limits::new(None, vec![zone]).unwrap();
    let e = dijkstra(&field, (good, far), &Distance, &limits).unwrap_err();
    assert!(e.to_string().contains("no-go"), "{e}");
    let steep = Heightfield::new(
        synthetic(
            SyntheticKind::Incline { angle_deg: 40.0 },
            [10.0, 10.0],
            0.5,
            0,
        )
        .unwrap(),
        Interpolation::Bicubic,
    );
    let e = dijkstra(
        &steep,
        (good, far),
        &Distance,
        &Limits::new(Some(30.0), vec![]).unwrap(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("slope"), "{e}");
}

#[test]
fn start_equal_to_goal_is_one_point_and_unreachable_is_not_found() {
    let field = flat(10);
    let p = Point2::new(3.3, 4.1);
    for r in [
        dijkstra(&field, (p, p), &Distance, &Limits::none()),
        astar(&field, (p, p), &Distance, &Limits::none()),
    ] {
        let r = r.unwrap();
        assert!(r.found && r.cost == 0.0 && r.path.len() == 1);
    }
    let mut h = field.grid().heights().to_vec();
    let nx = field.grid().nx();
    for iy in 0..field.grid().ny() {
        h[iy * nx + 10] = f64::NAN;
    }
    let split = Heightfield::new(
        ElevationGrid::from_heights(h, nx, field.grid().ny(), 0.5, [0.0, 0.0]).unwrap(),
        Interpolation::Bicubic,
    );
    let (a, b) = (Point2::new(1.0, 1.0), Point2::new(8.0, 8.0));
    let r = dijkstra(&split, (a, b), &Distance, &Limits::none()).unwrap();
    assert!(!r.found && r.path.is_empty() && r.cost.is_infinite());
    let q = rrt_star(
        &split,
        (a, b),
        &Distance,
        &Limits::none(),
        &RrtStarConfig {
            iterations: 300,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!q.found && q.path.is_empty());
}

// ---- parameters

#[test]
fn bad_weights_and_planner_parameters_are_named() {
    for w in [
        [0.5, 0.5, 0.0],
        [0.5, 0.5, 0.5],
        [-0.1, 0.6, 0.5],
        [f64::NAN, 0.5, 0.5],
    ] {
        let e = Combined::with_scales(w, [1.0; 3]).unwrap_err();
        assert!(
            matches!(
                e,
                PlanError::InvalidParameter {
                    name: "weights",
                    ..
                }
            ),
            "{e}"
        );
    }
    let field = flat(10);
    let (a, b) = (Point2::new(1.0, 1.0), Point2::new(8.0, 8.0));
    let bad = [
        (
            "iterations",
            RrtStarConfig {
                iterations: 0,
                ..Default::default()
            },
        ),
        (
            "time_budget",
            RrtStarConfig {
                time_budget: Some(-1.0),
                ..Default::default()
            },
        ),
        (
            "steer_length",
            RrtStarConfig {
                steer_length: Some(0.0),
                ..Default::default()
            },
        ),
        (
            "goal_radius",
            RrtStarConfig {
                goal_radius: -0.5,
                ..Default::default()
            },
        ),
    ];
    for (name, config) in bad {
        let e = rrt_star(&field, (a, b), &Distance, &Limits::none(), &config).unwrap_err();
        assert!(
            matches!(&e, PlanError::InvalidParameter { name: n, .. } if *n == name),
            "{name}: {e}"
        );
    }
    let e = evaluate(&[a, b], &field, Some(1e-12)).unwrap_err();
    assert!(
        matches!(e, PlanError::InvalidParameter { name: "step", .. }),
        "{e}"
    );
}

#[test]
fn absurd_heights_are_rejected_so_interpolation_cannot_overflow() {
    // Found by the grid_from_points fuzz target: heights near f64::MAX made the bicubic
    // derivatives overflow to NaN.
    let mut h = vec![0.0; 9];
    h[5] = -3.6e307;
    let e = ElevationGrid::from_heights(h, 3, 3, 0.5, [0.0, 0.0]).unwrap_err();
    assert!(
        matches!(
            e,
            TerrainError::InvalidParameter {
                name: "heights",
                ..
            }
        ),
        "{e}"
    );
    let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1.0, 1.0, 0.1], [0.5, 1.0, -3.6e307]]);
    let e =
        ElevationGrid::from_points(&cloud, 0.5, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap_err();
    assert!(e.to_string().contains("-36000"), "{e}");
}

#[test]
fn thread_counts_beyond_the_cap_are_refused_before_any_thread_starts() {
    // The count is checked when the `Threads` is made: a batch never sees a bad one.
    for n in [0, MAX_THREADS + 1, 100_000] {
        let e = Threads::new(n).unwrap_err();
        assert!(
            matches!(
                e,
                TerrainError::InvalidParameter {
                    name: "threads",
                    ..
                }
            ),
            "{e}"
        );
        let e = n.to_string().parse::<Threads>().unwrap_err();
        assert!(e.to_string().contains(&format!("threads = {n}")), "{e}");
    }
    let field = flat(10);
    let config = RrtStarConfig {
        iterations: 50,
        ..Default::default()
    };
    let most = Threads::new(MAX_THREADS).unwrap();
    let batch = Batch::seeds([0, 1]).with_threads(most);
    let runs = rrt_star_batch(
        &field,
        ([1.0, 1.0], [8.0, 8.0]),
        &Distance,
        &Limits::none(),
        &config,
        &batch,
    );
    assert_eq!(runs.map(|r| r.len()), Ok(2));
}
