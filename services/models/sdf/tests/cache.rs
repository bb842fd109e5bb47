//! Saved builds are reused only when the scene, the options and the code are the same, and a
//! damaged file is built again with a warning, never used.

use std::path::{Path, PathBuf};

use react_sdf::cache;
use react_sdf::map::{
    BuildOptions, MapSource, build_key, build_key_of, cache_path, obtain_from, obtain_surface,
    surface_cache_path, surface_key_of,
};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("react-sdf-cache-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A closed box as an OBJ file, `size` metres on a side.
fn write_box(path: &Path, size: f64) {
    let s = size;
    let corners = [
        [0.0, 0.0, 0.0],
        [s, 0.0, 0.0],
        [s, s, 0.0],
        [0.0, s, 0.0],
        [0.0, 0.0, s],
        [s, 0.0, s],
        [s, s, s],
        [0.0, s, s],
    ];
    let faces = [
        [1, 3, 2],
        [1, 4, 3],
        [5, 6, 7],
        [5, 7, 8],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 4, 8],
        [3, 8, 7],
        [4, 1, 5],
        [4, 5, 8],
    ];
    let mut text = String::new();
    for [x, y, z] in corners {
        text.push_str(&format!("v {x} {y} {z}\n"));
    }
    for [a, b, c] in faces {
        text.push_str(&format!("f {a} {b} {c}\n"));
    }
    std::fs::write(path, text).unwrap();
}

fn options(voxel: f64) -> BuildOptions {
    BuildOptions {
        voxel,
        margin: 0.3,
        scale: 1.0,
        offset: [0.0; 3],
    }
}

#[test]
fn a_map_is_built_again_when_the_scene_an_option_or_the_code_changes() {
    let dir = temp_dir("map");
    let scene = dir.join("box.obj");
    write_box(&scene, 1.0);
    let spec = scene.to_str().unwrap();
    let obtain = |options: &BuildOptions| {
        let source = MapSource::parse(spec).unwrap();
        let file = cache_path(&dir, &source, options).unwrap();
        obtain_from(&source, spec, options, Some(&file)).unwrap()
    };
    assert!(!obtain(&options(0.1)).cached, "the first build");
    assert!(obtain(&options(0.1)).cached, "the same build is read back");

    // Another option: another key, so built.
    assert!(!obtain(&options(0.12)).cached);

    // The scene file changed: its content is in the key.
    write_box(&scene, 1.1);
    let changed = obtain(&options(0.1));
    assert!(!changed.cached, "a changed scene is built again");
    assert!(obtain(&options(0.1)).cached);

    // A file saved by other code under the same name is built again: the key holds the
    // build of the code, and another build gives another key.
    let source = MapSource::parse(spec).unwrap();
    let other_build = shared_types::digest::build_id() ^ 1;
    assert_ne!(
        build_key_of(&source, &options(0.1), other_build).unwrap(),
        build_key(&source, &options(0.1)).unwrap()
    );
    let file = cache_path(&dir, &source, &options(0.1)).unwrap();
    let (_, saved) = cache::load_map(&file).unwrap();
    let foreign = build_key_of(&source, &options(0.1), other_build).unwrap();
    cache::save(&file, cache::MAP, foreign, &saved).unwrap();
    assert!(
        !obtain(&options(0.1)).cached,
        "another build's map is built again"
    );
    assert!(obtain(&options(0.1)).cached);
}

#[test]
fn a_damaged_map_or_surface_is_built_again_with_a_warning() {
    let dir = temp_dir("damaged");
    let spec = "scene:pipe";
    let source = MapSource::parse(spec).unwrap();
    let options = options(0.1);
    let map_file = cache_path(&dir, &source, &options).unwrap();
    let map = obtain_from(&source, spec, &options, Some(&map_file)).unwrap();
    let surface_file = surface_cache_path(&dir, &source, &options, 0.2).unwrap();
    let surface = obtain_surface(&source, &options, Some(&map), 0.2, Some(&surface_file)).unwrap();
    assert!(!surface.cached);
    let again = obtain_surface(&source, &options, Some(&map), 0.2, Some(&surface_file)).unwrap();
    assert!(again.cached);
    assert_eq!(again.mesh, surface.mesh, "read back exactly as built");

    for file in [&map_file, &surface_file] {
        let bytes = std::fs::read(file).unwrap();
        std::fs::write(file, &bytes[..bytes.len() - 7]).unwrap();
    }
    let rebuilt = obtain_from(&source, spec, &options, Some(&map_file)).unwrap();
    assert!(!rebuilt.cached);
    assert!(
        rebuilt.warnings.iter().any(|w| w.contains("corrupt map")),
        "{:?}",
        rebuilt.warnings
    );
    assert_eq!(rebuilt.grid.values, map.grid.values);
    let surface2 = obtain_surface(&source, &options, Some(&map), 0.2, Some(&surface_file)).unwrap();
    assert!(!surface2.cached);
    assert!(
        surface2
            .warnings
            .iter()
            .any(|w| w.contains("corrupt coverage surface")),
        "{:?}",
        surface2.warnings
    );
    // Both were saved again whole.
    assert!(
        obtain_from(&source, spec, &options, Some(&map_file))
            .unwrap()
            .cached
    );
    assert!(
        obtain_surface(&source, &options, Some(&map), 0.2, Some(&surface_file))
            .unwrap()
            .cached
    );

    // One flipped byte in the body fails the checksum.
    let mut bytes = std::fs::read(&map_file).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x40;
    std::fs::write(&map_file, &bytes).unwrap();
    let err = cache::load_map(&map_file).unwrap_err().to_string();
    assert!(err.contains("checksum"), "{err}");
}

#[test]
fn a_surface_key_changes_with_its_resolution_its_options_and_the_code() {
    let source = MapSource::parse("scene:pipe").unwrap();
    let build = shared_types::digest::build_id();
    let key = |o: &BuildOptions, edge: f64, b: u64| surface_key_of(&source, o, edge, b).unwrap();
    let base = key(&options(0.1), 0.2, build);
    assert_eq!(base, key(&options(0.1), 0.2, build));
    assert_ne!(base, key(&options(0.1), 0.3, build));
    assert_ne!(base, key(&options(0.05), 0.2, build));
    assert_ne!(base, key(&options(0.1), 0.2, build ^ 1));
}
