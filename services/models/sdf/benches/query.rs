//! Micro-benchmark of the SDF queries every model makes, trilinear distance and gradient at
//! seeded points round the basin pipe (5 cm map): `cargo bench -p react-sdf`. Map builds
//! are timed by `react bench sdf`.

use nalgebra::Vector3;
use react_sdf::map::{BuildOptions, obtain};
use react_sdf::sdf::SdfRef;

fn main() {
    divan::main();
}

/// Points in the box round the pipe, from a fixed xorshift sequence.
fn points(count: usize) -> Vec<Vector3<f64>> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| Vector3::new(-2.0 + 4.0 * next(), -2.0 + 4.0 * next(), 4.0 * next()))
        .collect()
}

fn pipe_map() -> react_sdf::map::Map {
    let options = BuildOptions {
        voxel: 0.05,
        margin: 3.0,
        ..BuildOptions::default()
    };
    obtain("scene:pipe", &options, None).expect("the built-in pipe scene")
}

/// Times `query` at the seeded points in turn, on the pipe's map.
fn bench_query<T>(bencher: divan::Bencher, query: impl Fn(&SdfRef<'_>, Vector3<f64>) -> T) {
    let map = pipe_map();
    let field = map.grid.view();
    let points = points(4096);
    let mut i = 0;
    bencher.bench_local(move || {
        i = (i + 1) % points.len();
        divan::black_box(query(&field, points[i]))
    });
}

#[divan::bench]
fn distance(bencher: divan::Bencher) {
    bench_query(bencher, |field, p| field.distance(p));
}

#[divan::bench]
fn gradient(bencher: divan::Bencher) {
    bench_query(bencher, |field, p| field.gradient(p));
}
