//! Arbitrary bytes through the PLY reader: it must return a cloud or a parse error, never
//! panic, hang or allocate beyond what the input can hold.
#![no_main]

use libfuzzer_sys::fuzz_target;
use roughplan_terrain::{TerrainError, io};

fuzz_target!(|data: &[u8]| {
    match io::parse_ply(data, "fuzz.ply".as_ref()) {
        Ok(cloud) => assert!(
            cloud
                .points()
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()))
        ),
        Err(TerrainError::Parse {
            location, message, ..
        }) => {
            assert!(
                location.starts_with("line ") || location.starts_with("byte offset "),
                "{location}"
            );
            assert!(!message.is_empty());
        }
        Err(e) => panic!("unexpected error variant: {e:?}"),
    }
});
