//! Micro-benchmark of one taut-tether update, the vehicle swinging to and fro round the basin
//! pipe with the tether wrapped once (5 cm map, clearance 0.2 m, δ = 5 cm): `cargo bench -p
//! react-tether-model`. The user-facing figure, with its percentiles, is `react bench tether`.

use nalgebra::Vector3;
use react_sdf::map::{BuildOptions, obtain};
use react_tether_model::taut::{TautTether, TetherParams};

fn main() {
    divan::main();
}

/// On a circle of radius 1 m round the pipe's axis (along x through y = 0, z = 1.5).
fn round_the_pipe(angle: f64) -> Vector3<f64> {
    Vector3::new(0.0, -angle.cos(), 1.5 + angle.sin())
}

#[divan::bench]
fn update_wrapped(bencher: divan::Bencher) {
    let options = BuildOptions {
        voxel: 0.05,
        margin: 3.0,
        ..BuildOptions::default()
    };
    let map = obtain("scene:pipe", &options, None).expect("the built-in pipe scene");
    let field = map.grid.view();
    let params = TetherParams {
        clearance: 0.2,
        delta: 0.05,
    };
    let mut tether = TautTether::new(Vector3::new(0.0, -2.5, 1.5), params);
    // One turn at 2 cm a step.
    let steps = (std::f64::consts::TAU / 0.02) as usize;
    for k in 0..=steps {
        tether.update(&field, round_the_pipe(k as f64 * 0.02));
    }
    // Then to and fro over a quarter turn, so that the wrap neither grows nor goes.
    let mut k = 0u64;
    bencher.bench_local(move || {
        k += 1;
        let swing = 0.8 * (k as f64 * 0.025).sin();
        tether.update(&field, round_the_pipe(std::f64::consts::TAU + swing));
        divan::black_box(tether.length())
    });
}
