//! Arbitrary bytes through the LAS/LAZ reader (written to a file, as the reader reads files):
//! it must return points inside the header's bounds or a parse error, never panic, hang or
//! allocate beyond what the file can hold.
#![no_main]

use libfuzzer_sys::fuzz_target;
use roughplan_terrain::{Aggregation, TerrainError, io};

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("roughplan-fuzz-{}.las", std::process::id()));
    std::fs::write(&path, data).unwrap();
    match io::read_las(&path, &io::LasFilter::all()) {
        Ok((cloud, info)) => {
            assert_eq!(cloud.len() as u64 + cloud.dropped_non_finite() as u64, info.points_kept);
        }
        Err(TerrainError::Parse { message, .. }) => assert!(!message.is_empty()),
        Err(TerrainError::Io { .. }) => {}
        Err(e) => panic!("unexpected error variant: {e:?}"),
    }
    // The streamed grid must refuse or build, within the cell guard.
    let _ = io::read_las_grid(&path, &io::LasFilter::all(), 0.5, Aggregation::Max, 1 << 20);
});
