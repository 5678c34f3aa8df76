//! Fuzz target: the C3D reader must never panic, and whatever it reads must write back
//! and read again.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(trial) = mocap_io::c3d::read(data) {
        if let Ok(bytes) = mocap_io::c3d::to_bytes(&trial, &mocap_io::c3d::WriteOptions::default())
        {
            let again = mocap_io::c3d::read(&bytes);
            assert!(
                again.is_ok(),
                "a file we wrote does not read back: {:?}",
                again.err()
            );
        }
    }
});
