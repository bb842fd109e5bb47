//! Exact Euclidean distance transform of a voxel grid (Felzenszwalb and Huttenlocher, 2012):
//! the squared distance from every voxel to the nearest site, by three separable passes of
//! the 1-D lower envelope of parabolas. Lines of each pass are split across threads.

use super::parallel::for_each_chunk;

/// Squared distance (in voxels²) from each voxel to the nearest voxel where `site` is true;
/// `f32::INFINITY` everywhere when there are no sites. Grid order: x fastest.
pub fn squared_distance(sites: &[bool], dims: [usize; 3]) -> Vec<f32> {
    let mut d: Vec<f32> = sites
        .iter()
        .map(|&s| if s { 0.0 } else { f32::INFINITY })
        .collect();
    let [nx, ny, nz] = dims;
    // Pass along x: lines are contiguous, one per (y, z).
    for_each_chunk(&mut d, nx, |_, line| transform_line(line));
    // Pass along y: each z-slab holds whole y-lines, gathered and scattered back.
    for_each_chunk(&mut d, nx * ny, |_, slab| {
        let mut line = vec![0.0; ny];
        for x in 0..nx {
            for y in 0..ny {
                line[y] = slab[x + y * nx];
            }
            transform_line(&mut line);
            for y in 0..ny {
                slab[x + y * nx] = line[y];
            }
        }
    });
    // Pass along z: z-lines span the slabs, so this pass runs on a copy with z fastest.
    let mut zx = transpose_z_to_fastest(&d, dims);
    for_each_chunk(&mut zx, nz, |_, line| transform_line(line));
    // Back to x-fastest order.
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                d[x + nx * (y + ny * z)] = zx[z + nz * (x + nx * y)];
            }
        }
    }
    d
}

fn transpose_z_to_fastest(d: &[f32], [nx, ny, nz]: [usize; 3]) -> Vec<f32> {
    let mut out = vec![0.0; d.len()];
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                out[z + nz * (x + nx * y)] = d[x + nx * (y + ny * z)];
            }
        }
    }
    out
}

/// In place: `f[q] = min_p (q - p)² + f[p]`, the 1-D squared distance transform of a
/// sampled function, in linear time.
fn transform_line(f: &mut [f32]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let input: Vec<f32> = f.to_vec();
    let Some(first) = input.iter().position(|x| x.is_finite()) else {
        return;
    };
    // Sites of the parabolas in the lower envelope, and the boundaries between them.
    let mut v = vec![first; n];
    let mut z = vec![f32::INFINITY; n + 1];
    z[0] = f32::NEG_INFINITY;
    let mut k = 0;
    let parabola = |p: usize| input[p] + (p * p) as f32;
    for (q, value) in input.iter().enumerate().skip(first + 1) {
        if !value.is_finite() {
            continue;
        }
        // Where q's parabola crosses the envelope's last; z[0] is -inf, so k stays >= 0.
        let mut s;
        loop {
            let p = v[k];
            s = (parabola(q) - parabola(p)) / (2.0 * (q - p) as f32);
            if s > z[k] {
                break;
            }
            k -= 1;
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    let mut j = 0;
    for (q, out) in f.iter_mut().enumerate() {
        while z[j + 1] < q as f32 {
            j += 1;
        }
        let p = v[j];
        let dq = q as f32 - p as f32;
        *out = dq * dq + input[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over all sites, on a small random grid.
    #[test]
    fn matches_brute_force_on_random_grids() {
        let dims = [9, 7, 5];
        let n = dims.iter().product();
        let mut rng = shared_types::rng::SplitMix64::new(12345);
        for round in 0..20 {
            let sites: Vec<bool> = (0..n).map(|_| rng.below(17) == round % 3).collect();
            let got = squared_distance(&sites, dims);
            let coords = |i: usize| [i % 9, (i / 9) % 7, i / 63];
            for (i, &got) in got.iter().enumerate() {
                let want = (0..n)
                    .filter(|&j| sites[j])
                    .map(|j| {
                        let (a, b) = (coords(i), coords(j));
                        (0..3)
                            .map(|k| (a[k] as f32 - b[k] as f32).powi(2))
                            .sum::<f32>()
                    })
                    .fold(f32::INFINITY, f32::min);
                assert_eq!(got, want, "voxel {i} of round {round}");
            }
        }
    }
}
