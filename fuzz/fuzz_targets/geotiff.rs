//! Arbitrary bytes through the GeoTIFF DEM reader (written to a file): it must return a grid
//! within the cell guard or an error naming the problem, never panic or hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use roughplan_terrain::{TerrainError, io};

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("roughplan-fuzz-{}.tif", std::process::id()));
    std::fs::write(&path, data).unwrap();
    match io::read_geotiff(&path, 1 << 20) {
        Ok((grid, info)) => {
            assert_eq!((grid.nx() as u32, grid.ny() as u32), info.size);
            assert!(grid.resolution() > 0.0);
        }
        Err(TerrainError::Parse { message, .. }) => assert!(!message.is_empty()),
        Err(
            TerrainError::GridTooLarge { .. }
            | TerrainError::InvalidShape { .. }
            | TerrainError::AllUnknown { .. }
            | TerrainError::Io { .. },
        ) => {}
        Err(e) => panic!("unexpected error variant: {e:?}"),
    }
});
