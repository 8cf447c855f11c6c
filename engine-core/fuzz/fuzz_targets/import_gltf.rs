//! Fuzz target for the glTF/GLB importer: any bytes must give Ok or a typed error, never a
//! panic, hang or unbounded allocation (libFuzzer's -rss_limit_mb catches the last).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(asset) = engine_core::gltf::load_slice(data, None, "fuzz.gltf") {
        for mesh in &asset.meshes {
            for p in &mesh.primitives {
                assert!(p.indices.iter().all(|&i| (i as usize) < p.positions.len()));
                assert_eq!(p.normals.len(), p.positions.len());
            }
        }
        for scene in &asset.scenes {
            let _ = engine_core::summary::SceneSummary::of(&asset, scene);
        }
    }
});
