//! `react sdf`: build a map from a scene and save it, or query a saved map.

use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use react_sdf::map::{BuildOptions, obtain, surface_mesh};
use react_sdf::mesh::write_obj;

#[derive(clap::Subcommand, Debug)]
pub enum SdfCommand {
    /// Build the SDF of a scene and save it (reused when the inputs hash the same).
    Build {
        /// `scene:pipe`, `scene:pipe-rack`, `scene:pipe-network`, or a .pcd/.ply/.obj/.stl file.
        input: String,
        #[command(flatten)]
        options: BuildOptions,
        /// The map file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// Build even if the output was saved from the same inputs.
        #[arg(long)]
        force: bool,
        /// Also write the scene's surface as an OBJ mesh (extracted from the SDF for scans).
        #[arg(long)]
        surface: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Signed distances at points: reads `x,y,z` rows, writes `x,y,z,distance` rows.
    Query {
        /// A saved map (or anything `react sdf build` takes, built with the default options).
        map: String,
        /// CSV of `x,y,z` rows (a header row is allowed).
        #[arg(long)]
        points: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(command: SdfCommand) -> anyhow::Result<()> {
    match command {
        SdfCommand::Build {
            input,
            options,
            output,
            force,
            surface,
            json,
        } => build(&input, &options, &output, force, surface.as_deref(), json),
        SdfCommand::Query { map, points, json } => query(&map, &points, json),
    }
}

/// `react sdf build`: builds (or reuses) the map of `input`, saved to `output`, and its
/// surface if asked, and reports it.
fn build(
    input: &str,
    options: &BuildOptions,
    output: &Path,
    force: bool,
    surface: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    if force && output.exists() {
        std::fs::remove_file(output).map_err(|e| anyhow::anyhow!("{}: {e}", output.display()))?;
    }
    let map = obtain(input, options, Some(output))?;
    for warning in &map.warnings {
        tracing::warn!("{input}: {warning}");
    }
    let triangles = match surface {
        Some(path) => {
            let mesh = surface_mesh(input, options, &map)?;
            write_obj(path, &mesh)?;
            Some(mesh.triangles.len())
        }
        None => None,
    };
    let bounds = map.grid.view().bounds();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "output": output,
                "dims": map.grid.dims,
                "voxels": map.grid.values.len(),
                "voxel": map.grid.voxel_size,
                "bytes": map.grid.values.len() * 4,
                "bounds": { "min": bounds.min, "max": bounds.max },
                "build_ms": map.build_seconds * 1e3,
                "cached": map.cached,
                "signed": map.signed,
                "dropped_points": map.dropped_points,
                "surface_triangles": triangles,
                "peak_rss_mb": peak_rss_mb(),
                "warnings": map.warnings,
            })
        );
    } else {
        println!(
            "{}: {:?} voxels of {} m{}, {:.0} ms{}",
            output.display(),
            map.grid.dims,
            map.grid.voxel_size,
            if map.signed { "" } else { " (unsigned)" },
            map.build_seconds * 1e3,
            if map.cached { " (reused)" } else { "" }
        );
    }
    Ok(())
}

/// `react sdf query`: the signed distance of `map` at each of `points`, on stdout.
fn query(map: &str, points: &Path, json: bool) -> anyhow::Result<()> {
    let map = obtain(map, &BuildOptions::default(), None)?;
    let view = map.grid.view();
    let points = react_tether_model::points::read_csv(points)?;
    let rows: Vec<([f64; 3], f64)> = points
        .iter()
        .map(|p| ([p.x, p.y, p.z], view.distance(Vector3::new(p.x, p.y, p.z))))
        .collect();
    let mut out = std::io::stdout().lock();
    let written = if json {
        let rows: Vec<_> = rows
            .iter()
            .map(|(p, d)| serde_json::json!({"x": p[0], "y": p[1], "z": p[2], "distance": d}))
            .collect();
        writeln!(out, "{}", serde_json::json!({ "points": rows }))
    } else {
        rows.iter()
            .try_for_each(|(p, d)| writeln!(out, "{},{},{},{d}", p[0], p[1], p[2]))
    };
    written.map_err(|e| anyhow::anyhow!("stdout: {e}"))
}

/// The process's peak resident memory (MB), from getrusage.
pub fn peak_rss_mb() -> f64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage fills the struct it is given; RUSAGE_SELF is always valid.
    let ok = unsafe { libc::getrusage(libc::RUSAGE_SELF, usage.as_mut_ptr()) } == 0;
    if !ok {
        return f64::NAN;
    }
    // SAFETY: initialised by the successful call above. Linux reports kilobytes.
    unsafe { usage.assume_init() }.ru_maxrss as f64 / 1024.0
}
