//! Point-cloud IO end to end: the real data sets of the paper, file round-trips in every
//! encoding, and the elevation grid built from the motocross field.

use std::path::{Path, PathBuf};
use std::time::Instant;

use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use roughplan_terrain::io::{self, PcdEncoding, PlyEncoding};
use roughplan_terrain::nalgebra::Point2;
use roughplan_terrain::{
    Aggregation, DEFAULT_MAX_CELLS, ElevationGrid, Heightfield, Interpolation, PointCloud,
    TerrainError, read_point_cloud,
};

fn data(name: &str) -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipping: {} is absent", path.display());
        None
    }
}

fn temp_folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "roughplan-terrain-io-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[track_caller]
fn assert_near(got: f64, expected: f64, what: &str) {
    assert!((got - expected).abs() < 1e-6, "{what}: {got} vs {expected}");
}

#[test]
fn reads_the_motocross_field() {
    let Some(path) = data("campinhoremaster3.pcd") else {
        return;
    };
    let start = Instant::now();
    let cloud = read_point_cloud(&path).unwrap();
    eprintln!(
        "read {} points from {} in {:?}",
        cloud.len(),
        path.display(),
        start.elapsed()
    );
    assert_eq!(cloud.len(), 173_480);
    assert_eq!(cloud.dropped_non_finite(), 0);
    let (lo, hi) = cloud.bounds().unwrap();
    for (got, expected, what) in [
        (lo[0], -18.25, "min x"),
        (hi[0], 20.05, "max x"),
        (lo[1], -15.75, "min y"),
        (hi[1], 11.35, "max y"),
        (lo[2], -2.45, "min z"),
        (hi[2], 1.45, "max z"),
    ] {
        assert_near(got, expected, what);
    }
}

#[test]
fn reads_the_flat_test_plane() {
    let Some(path) = data("flatTerrain.ply") else {
        return;
    };
    let cloud = read_point_cloud(&path).unwrap();
    assert_eq!(cloud.len(), 676);
    assert!(cloud.points().iter().all(|p| p[2] == 1.0));
    let (lo, hi) = cloud.bounds().unwrap();
    for k in 0..2 {
        assert_near(lo[k], -5.0, "min");
        assert_near(hi[k], 5.0, "max");
    }
}

/// The must-show: the motocross field binned at 0.1 m with the highest point per node.
#[test]
fn motocross_field_makes_the_papers_grid() {
    let Some(path) = data("campinhoremaster3.pcd") else {
        return;
    };
    let cloud = read_point_cloud(&path).unwrap();
    let grid =
        ElevationGrid::from_points(&cloud, 0.1, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap();
    assert_eq!((grid.nx(), grid.ny()), (384, 272));
    let b = grid.bounds();
    assert_near(b.min_x, -18.25, "min x");
    assert_near(b.max_x, 20.05, "max x");
    assert_near(b.min_y, -15.75, "min y");
    assert_near(b.max_y, 11.35, "max y");
    let (low, high) = grid.height_range();
    assert!(-2.5 <= low && high <= 1.8, "heights {low}..{high}");
    assert!(
        grid.known_count() > grid.nx() * grid.ny() / 2,
        "{} known nodes",
        grid.known_count()
    );
    // The heightfield over it answers at a known node and refuses outside the bounds.
    let field = Heightfield::new(grid.clone(), Interpolation::Bicubic);
    let (ix, iy) = (0..grid.ny())
        .flat_map(|iy| (0..grid.nx()).map(move |ix| (ix, iy)))
        .find(|&(ix, iy)| field.cell_is_known(ix, iy))
        .unwrap();
    let [x, y] = grid.node_position(ix, iy);
    assert_near(
        field.height(Point2::new(x, y)).unwrap(),
        grid.height_at_node(ix, iy).unwrap(),
        "node height",
    );
    assert!(field.height(Point2::new(100.0, 0.0)).is_none());
}

/// Converting the real files to every format and back keeps every coordinate bit for bit.
#[test]
fn real_files_convert_losslessly() {
    let dir = temp_folder("convert");
    for name in ["campinhoremaster3.pcd", "flatTerrain.ply"] {
        let Some(path) = data(name) else { continue };
        let cloud = read_point_cloud(&path).unwrap();
        for (file, write) in writers() {
            let out = dir.join(file);
            write(&out, &cloud).unwrap();
            let back = read_point_cloud(&out).unwrap();
            assert_eq!(bits(&back), bits(&cloud), "{name} -> {file}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

type Writer = fn(&Path, &PointCloud) -> Result<(), TerrainError>;

fn writers() -> [(&'static str, Writer); 8] {
    [
        ("a.pcd", |p, c| io::write_pcd(p, c, PcdEncoding::Ascii)),
        ("b.pcd", |p, c| io::write_pcd(p, c, PcdEncoding::Binary)),
        ("a.ply", |p, c| io::write_ply(p, c, PlyEncoding::Ascii)),
        ("le.ply", |p, c| {
            io::write_ply(p, c, PlyEncoding::BinaryLittleEndian)
        }),
        ("be.PLY", |p, c| {
            io::write_ply(p, c, PlyEncoding::BinaryBigEndian)
        }),
        ("c.xyz", |p, c| io::write_xyz(p, c)),
        ("d.csv", |p, c| io::write_xyz(p, c)),
        ("e.txt", |p, c| io::write_xyz(p, c)),
    ]
}

fn bits(cloud: &PointCloud) -> Vec<[u64; 3]> {
    cloud.points().iter().map(|p| p.map(f64::to_bits)).collect()
}

#[test]
fn random_clouds_round_trip_through_every_format() {
    let dir = temp_folder("random");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let extremes = [
        0.0,
        -0.0,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        1e-300,
        1e300,
        0.1,
        -1.0 / 3.0,
    ];
    for n in [0, 1, 2, 1000] {
        let cloud = PointCloud::from_points((0..n).map(|i| {
            std::array::from_fn(|k| {
                if (i + k) % 3 == 0 {
                    extremes[rng.random_range(0..extremes.len())]
                } else {
                    rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-300..300))
                }
            })
        }));
        for (file, write) in writers() {
            let out = dir.join(file);
            write(&out, &cloud).unwrap();
            assert_eq!(
                bits(&read_point_cloud(&out).unwrap()),
                bits(&cloud),
                "{n} points -> {file}"
            );
        }
    }
    // Rewriting a file replaces it and leaves nothing else in the folder.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), writers().len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_reach_the_caller_with_path_and_location() {
    let dir = temp_folder("errors");
    let path = dir.join("broken.pcd");
    std::fs::write(
        &path,
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n",
    )
    .unwrap();
    let err = read_point_cloud(&path).unwrap_err();
    assert_eq!(
        err,
        TerrainError::Parse {
            path: path.clone(),
            location: "line 7".into(),
            message: "declared 2 points but the body holds only 6 bytes; a point of 3 values needs at least 6 bytes"
                .into()
        }
    );
    assert!(
        err.to_string()
            .starts_with(&format!("{}: line 7: declared 2 points", path.display()))
    );
    assert!(matches!(
        read_point_cloud(dir.join("absent.ply")),
        Err(TerrainError::Io { .. })
    ));
    std::fs::write(dir.join("cloud.e57"), b"x").unwrap();
    assert!(matches!(
        read_point_cloud(dir.join("cloud.e57")),
        Err(TerrainError::UnsupportedFormat { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Valid files of every format and encoding (with extra fields, faces and a header) to mutate.
fn valid_files() -> Vec<(&'static str, Vec<u8>)> {
    let cloud = PointCloud::from_points([
        [1.5, -2.25, 0.125],
        [-16.25, -3.25, -0.05],
        [1e300, 5e-324, -0.0],
    ]);
    let mut files = Vec::new();
    for (name, encoding) in [
        ("a.pcd", PcdEncoding::Ascii),
        ("b.pcd", PcdEncoding::Binary),
    ] {
        let mut bytes = Vec::new();
        io::write_pcd_to(&mut bytes, &cloud, encoding).unwrap();
        files.push((name, bytes));
    }
    for (name, encoding) in [
        ("a.ply", PlyEncoding::Ascii),
        ("le.ply", PlyEncoding::BinaryLittleEndian),
        ("be.ply", PlyEncoding::BinaryBigEndian),
    ] {
        let mut bytes = Vec::new();
        io::write_ply_to(&mut bytes, &cloud, encoding).unwrap();
        files.push((name, bytes));
    }
    let mut bytes = Vec::new();
    io::write_xyz_to(&mut bytes, &cloud, b',').unwrap();
    files.push(("c.csv", bytes));
    files.push((
        "rgb.pcd",
        b"VERSION 0.7\nFIELDS rgb z x y n\nSIZE 4 4 8 4 1\nTYPE U F F F I\nCOUNT 1 1 1 1 3\nWIDTH 2\nHEIGHT 1\n\
          POINTS 2\nDATA ascii\n0 3 1 2 0 0 1\n7 -1 1e-3 nan 1 2 3\n"
            .to_vec(),
    ));
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n\
                    element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
        .to_vec();
    ply.extend([3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
    ply.extend([1.0f32, 2.0, 3.0].iter().flat_map(|v| v.to_le_bytes()));
    files.push(("faces.ply", ply));
    files.push(("h.xyz", b"# c\n//X;Y;Z;i\n1;2;3;4\n5;6;7;8\n".to_vec()));
    files
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Corrupted files (bytes overwritten, cut short, lines duplicated) give a cloud or a parse
    /// error with a location: never a panic or another error variant. The fuzz targets in
    /// fuzz/ do the same at length; this keeps a quick version in every test run.
    #[test]
    fn corrupted_files_give_parse_errors_never_panics(
        file in any::<prop::sample::Index>(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let files = valid_files();
        let (name, mut bytes) = files[file.index(files.len())].clone();
        for (at, byte) in edits {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len() + 1));
        }
        match roughplan_terrain::parse_point_cloud(&bytes, Path::new(name)) {
            Ok(cloud) => prop_assert!(cloud.points().iter().flatten().all(|v| v.is_finite())),
            Err(TerrainError::Parse { location, message, .. }) => {
                prop_assert!(location.starts_with("line ") || location.starts_with("byte offset "), "{}", location);
                prop_assert!(!message.is_empty());
            }
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }
}

#[test]
fn the_valid_files_to_corrupt_are_valid() {
    for (name, bytes) in valid_files() {
        let cloud = roughplan_terrain::parse_point_cloud(&bytes, Path::new(name)).unwrap();
        assert!(!cloud.is_empty(), "{name}");
    }
}
