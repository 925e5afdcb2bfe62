//! Command-line flags (DESIGN.md's contract) and their validation.

use std::path::PathBuf;

use candela_core::driver::{CacheSettings, CoverageProbe, RefineSchedule, RenderMode};
use candela_core::irradiance::{LookupKind, PlacementParams, RefineParams};
use clap::{Args, Parser, Subcommand, ValueEnum};

/// Candela: a hybrid irradiance-cache + adaptive path tracer.
#[derive(Parser, Debug)]
#[command(name = "candela", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render an OBJ scene (or the built-in Cornell box with the Utah teapot) to EXR or PNG.
    Render(RenderArgs),
    /// Trace a file of rays through the kd-tree and write the closest hits.
    Trace(TraceArgs),
    /// Measure speed against error: render at a ladder of thresholds or spp, compare each image
    /// with a reference, write PREFIX.csv (after a second of untimed 1-spp warm-up renders).
    Bench(BenchArgs),
}

/// Backends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The scalar CPU backend.
    Cpu,
    /// The wgpu (GPU) backend.
    Wgpu,
}

/// Integrators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// Unidirectional path tracing with NEE and MIS (unbiased).
    Pt,
    /// Irradiance cache for secondary diffuse light + path tracing.
    Hybrid,
}

impl Mode {
    /// The driver's mode.
    pub fn render_mode(self) -> RenderMode {
        match self {
            Mode::Pt => RenderMode::Pt,
            Mode::Hybrid => RenderMode::Hybrid,
        }
    }

    /// Shadow rays per camera vertex when `--shadow-rays` is not given: the paper's 4 in hybrid
    /// mode, 1 in pt mode.
    pub fn default_shadow_rays(self) -> u32 {
        match self {
            Mode::Pt => 1,
            Mode::Hybrid => 4,
        }
    }
}

/// The hybrid mode's cache flags, shared by `render` and `bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct CacheArgs {
    /// Hybrid mode: gather strata per cache record, MxN (M·N rays, a multiple of 32) [default: 8x16].
    #[arg(long = "gather-strata", value_parser = parse_strata, default_value = "8x16")]
    pub gather_strata: (u32, u32),
    /// Hybrid mode, with `--gather-refine upfront`: target RMS relative error of the cache
    /// records' irradiance (weighed by each point's share of indirect light); the noisiest
    /// records are gathered again until it is met. 0 = one gather per record, with either
    /// `--gather-refine`.
    #[arg(long = "gather-error", value_parser = parse_gather_error, default_value = "0.03")]
    pub gather_error: f32,
    /// Hybrid mode: gathers per record at most (the first included), 1–64.
    #[arg(long = "gather-rounds", default_value = "8", value_parser = clap::value_parser!(u32).range(1..=64), allow_negative_numbers = true)]
    pub gather_rounds: u32,
    /// Hybrid mode: coverage passes after the first gather, 0–2 (each adds records where the
    /// cache leaves pixels uncovered; a lookup that still misses falls back to path tracing).
    #[arg(long = "coverage-passes", default_value = "1", value_parser = clap::value_parser!(u32).range(0..=2), allow_negative_numbers = true)]
    pub coverage_passes: u32,
    /// Hybrid mode: predict the first coverage pass from a first-hit probe of the placement's
    /// gather rays and gather its records with the placement's, in one gather (`on`), or test
    /// the gathered records and gather the pass's records after them (`off`); `auto` probes
    /// where gathers are latency-bound (wgpu) and not on the CPU backend.
    #[arg(long = "coverage-probe", value_enum, default_value = "auto")]
    pub coverage_probe: ProbeChoice,
    /// Hybrid mode: a coverage pass adds at most one record per N×N block of G-buffer texels
    /// that the cache leaves uncovered, 1–16 (smaller: more records in each pass, so fewer
    /// are left for the next).
    #[arg(long = "coverage-block", default_value = "2", value_parser = clap::value_parser!(u32).range(1..=16), allow_negative_numbers = true)]
    pub coverage_block: u32,
    /// Hybrid mode: frame pixels a texel, along each axis, of the G-buffer the cache is placed
    /// on (its "rate"): 1 = every pixel, N = one texel per N×N block, `auto` = 1 up to 512×384
    /// pixels and the largest N that keeps at least 512×384 texels above (2 at 1024×768).
    #[arg(long = "cache-scale", value_parser = parse_cache_scale, default_value = "auto")]
    pub cache_scale: u32,
    /// Hybrid mode: when the extra gather rounds are decided: `balanced` weighs the cache's
    /// frozen noise against the film's, and their cost in rays, once every tile has two samples
    /// (rounds for the samples the render plans; a short render gathers once); `upfront`
    /// refines in the cache phase until `--gather-error` is met.
    #[arg(long = "gather-refine", value_enum, default_value = "balanced")]
    pub gather_refine: GatherRefine,
    /// Hybrid mode: the cache's lookup structure (same answers, different speed; wgpu looks up
    /// the grid only) [default: octree on the CPU backend, grid on wgpu].
    #[arg(long = "lookup", value_enum)]
    pub lookup: Option<Lookup>,
}

/// Whether the cache phase predicts its first coverage pass (`--coverage-probe`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProbeChoice {
    /// Where the device's gathers are latency-bound (wgpu).
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

/// When the cache's extra gather rounds are decided (`--gather-refine`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GatherRefine {
    /// By the render, once the film's error can be weighed against the cache's.
    Balanced,
    /// In the cache phase, against `--gather-error`.
    Upfront,
}

/// Irradiance-cache lookup structures (`--lookup`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Lookup {
    /// The hashed multi-level grid (ALGORITHMS §9's recommendation), what the GPU kernels walk.
    Grid,
    /// The paper's multiple-reference octree: fewer records weighed per lookup, cheaper on the
    /// host (BENCHMARKS §6, session 11).
    Octree,
}

impl CacheArgs {
    /// The cache settings these flags ask for on `backend` (the rest at their defaults); an
    /// error for a lookup structure the backend cannot walk.
    pub fn settings(&self, backend: Backend) -> Result<CacheSettings, String> {
        let lookup = match (self.lookup, backend) {
            (Some(Lookup::Grid), _) | (None, Backend::Wgpu) => LookupKind::HashGrid,
            (Some(Lookup::Octree) | None, Backend::Cpu) => LookupKind::Octree,
            (Some(Lookup::Octree), Backend::Wgpu) => {
                return Err(
                    "--lookup octree: the wgpu backend looks up the hashed grid only \
                            (use --lookup grid or --backend cpu)"
                        .into(),
                )
            }
        };
        Ok(CacheSettings {
            placement: PlacementParams {
                coverage_block_px: self.coverage_block,
                ..PlacementParams::default()
            },
            strata: self.gather_strata,
            refine: RefineParams {
                tolerance: self.gather_error,
                max_rounds: self.gather_rounds,
            },
            coverage_passes: self.coverage_passes,
            coverage_probe: match self.coverage_probe {
                ProbeChoice::Auto => CoverageProbe::Auto,
                ProbeChoice::On => CoverageProbe::On,
                ProbeChoice::Off => CoverageProbe::Off,
            },
            gbuffer_scale: self.cache_scale,
            lookup,
            refine_schedule: match self.gather_refine {
                GatherRefine::Balanced => RefineSchedule::Balanced,
                GatherRefine::Upfront => RefineSchedule::Upfront,
            },
            ..CacheSettings::default()
        })
    }
}

/// Tuning of the wgpu backend, shared by `render` and `bench` (ignored by the CPU backend).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct WgpuArgs {
    /// wgpu backend: live paths at or below which a pass's bounce loop runs each path to its end
    /// in one kernel instead of bounce by bounce (0 = never; a pass that starts with fewer runs
    /// as a single megakernel) [default: 65536].
    #[arg(long = "tail-lanes", allow_negative_numbers = true)]
    pub tail_lanes: Option<u32>,
    /// wgpu backend: bounces recorded per submission before the loop checks, without stalling,
    /// whether its paths have ended or few enough are left for the tail kernel (0 = the
    /// stage-by-stage loop that reads the lane count back every bounce) [default: 2].
    #[arg(long = "bounce-chunk")]
    pub bounce_chunk: Option<u32>,
}

/// Traversal kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Traversal {
    /// Merged traverse+intersect.
    Merged,
    /// The paper's split traversal / intersection with kd-restart.
    Split,
}

/// Camera flags shared by `render` and `bench`.
#[derive(Args, Debug, Clone, Default)]
pub struct CameraArgs {
    /// Image width in pixels [default: the scene's camera.json, else 1024].
    #[arg(long, value_parser = parse_dim, allow_negative_numbers = true)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the scene's camera.json, else 768].
    #[arg(long, value_parser = parse_dim, allow_negative_numbers = true)]
    pub height: Option<u32>,
    /// Eye position X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<[f32; 3]>,
    /// Point looked at X,Y,Z.
    #[arg(long = "look-at", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<[f32; 3]>,
    /// Up vector X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees, strictly between 0 and 180.
    #[arg(long, value_parser = parse_fov, allow_negative_numbers = true)]
    pub fov: Option<f32>,
    /// Lens radius (depth of field); 0 = pinhole.
    #[arg(long, value_parser = parse_nonneg, allow_negative_numbers = true)]
    pub aperture: Option<f32>,
    /// Distance to the plane in focus.
    #[arg(long = "focus-distance", value_parser = parse_pos, allow_negative_numbers = true)]
    pub focus_distance: Option<f32>,
    /// Shutter interval OPEN,CLOSE.
    #[arg(long, value_parser = parse_vec2, allow_hyphen_values = true)]
    pub shutter: Option<[f32; 2]>,
}

/// Flags of `candela render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// OBJ scene; omit for the built-in Cornell box with the Utah teapot.
    pub scene: Option<PathBuf>,
    /// Output image: .exr (linear float) or .png (sRGB).
    #[arg(short = 'o', long = "output", default_value = "candela.png")]
    pub output: PathBuf,
    /// Camera.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// Integrator: `hybrid` (irradiance cache for secondary diffuse light, the rest path
    /// traced; reaches a given error 3–20× sooner, BENCHMARKS §6) or `pt` (unbiased).
    #[arg(long, value_enum, default_value = "hybrid")]
    pub mode: Mode,
    /// Error threshold of the adaptive sampler (a tile stops when its largest per-pixel error
    /// estimate falls below it).
    #[arg(long, default_value = "0.02", value_parser = parse_pos, allow_negative_numbers = true)]
    pub error: f32,
    /// Samples per pixel before a tile may stop [default: 16, or --max-spp where that is
    /// smaller].
    #[arg(long = "min-spp", value_parser = parse_spp, allow_negative_numbers = true)]
    pub min_spp: Option<u32>,
    /// Samples per pixel after which a tile stops.
    #[arg(long = "max-spp", default_value = "4096", value_parser = parse_spp, allow_negative_numbers = true)]
    pub max_spp: u32,
    /// Stop after this many seconds and write the image so far.
    #[arg(long = "time-limit", value_parser = parse_pos, allow_negative_numbers = true)]
    pub time_limit: Option<f32>,
    /// CPU threads (0 = all cores, at most 1024).
    #[arg(long, default_value = "0", value_parser = parse_threads, allow_negative_numbers = true)]
    pub threads: usize,
    /// Random seed.
    #[arg(long, default_value = "0", allow_negative_numbers = true)]
    pub seed: u32,
    /// Maximum path depth (32 matches the references).
    #[arg(long = "max-depth", default_value = "32", value_parser = clap::value_parser!(u32).range(1..=1024), allow_negative_numbers = true)]
    pub max_depth: u32,
    /// Shadow rays per path vertex [default: 1 in pt mode, 4 in hybrid mode (the paper's)].
    #[arg(long = "shadow-rays", value_parser = clap::value_parser!(u32).range(1..=32), allow_negative_numbers = true)]
    pub shadow_rays: Option<u32>,
    /// Hybrid mode: the irradiance cache's flags.
    #[command(flatten)]
    pub cache: CacheArgs,
    /// wgpu backend tuning.
    #[command(flatten)]
    pub wgpu: WgpuArgs,
    /// Tile edge in pixels.
    #[arg(long = "tile-size", default_value = "16", value_parser = parse_tile, allow_negative_numbers = true)]
    pub tile_size: u32,
    /// Traversal kernels.
    #[arg(long, value_enum, default_value = "merged")]
    pub traversal: Traversal,
    /// Write render statistics as JSON here.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress line.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// Flags of `candela trace`.
#[derive(Args, Debug)]
pub struct TraceArgs {
    /// OBJ scene.
    pub scene: PathBuf,
    /// Rays: little-endian records of 8 f32 (origin xyz, direction xyz, tmin, tmax).
    #[arg(long)]
    pub rays: PathBuf,
    /// Hits out: records (t f32, triangle u32, u f32, v f32); triangle = 0xFFFFFFFF for a miss.
    #[arg(long)]
    pub hits: PathBuf,
    /// Backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// Traversal kernels.
    #[arg(long, value_enum, default_value = "merged")]
    pub traversal: Traversal,
    /// CPU threads (0 = all cores, at most 1024).
    #[arg(long, default_value = "0", value_parser = parse_threads, allow_negative_numbers = true)]
    pub threads: usize,
}

fn parse_f32(s: &str) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not a finite number"));
    }
    Ok(v)
}

fn parse_list<const N: usize>(s: &str) -> Result<[f32; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated numbers, got '{s}'"));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_f32(p)?;
    }
    Ok(out)
}

fn parse_vec3(s: &str) -> Result<[f32; 3], String> {
    parse_list::<3>(s)
}

fn parse_vec2(s: &str) -> Result<[f32; 2], String> {
    let v = parse_list::<2>(s)?;
    if v[0] > v[1] {
        return Err(format!("shutter open {} is after close {}", v[0], v[1]));
    }
    Ok(v)
}

fn parse_pos(s: &str) -> Result<f32, String> {
    let v = parse_f32(s)?;
    if v <= 0.0 {
        return Err(format!("'{s}' must be greater than 0"));
    }
    Ok(v)
}

fn parse_nonneg(s: &str) -> Result<f32, String> {
    let v = parse_f32(s)?;
    if v < 0.0 {
        return Err(format!("'{s}' must not be negative"));
    }
    Ok(v)
}

fn parse_fov(s: &str) -> Result<f32, String> {
    let v = parse_f32(s)?;
    if !(v > 0.0 && v < 180.0) {
        return Err(format!(
            "field of view '{s}' must lie strictly between 0 and 180 degrees"
        ));
    }
    Ok(v)
}

/// Largest image edge accepted.
pub const MAX_DIM: u32 = 16384;

fn parse_dim(s: &str) -> Result<u32, String> {
    let v: u32 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a positive whole number"))?;
    if v == 0 || v > MAX_DIM {
        return Err(format!("'{s}' must be between 1 and {MAX_DIM}"));
    }
    Ok(v)
}

/// `--min-spp` when it is not given (lowered to `--max-spp` where that is smaller).
const DEFAULT_MIN_SPP: u32 = 16;

/// The samples-per-pixel range of `--min-spp` (given or not) and `--max-spp`: a `--max-spp` below
/// the default minimum lowers that minimum, and a `--min-spp` given above `--max-spp` is an
/// error naming both.
pub fn spp_range(min_spp: Option<u32>, max_spp: u32) -> Result<(u32, u32), String> {
    match min_spp {
        Some(min) if min > max_spp => Err(format!(
            "--min-spp {min} is larger than --max-spp {max_spp}"
        )),
        Some(min) => Ok((min, max_spp)),
        None => Ok((DEFAULT_MIN_SPP.min(max_spp), max_spp)),
    }
}

fn parse_spp(s: &str) -> Result<u32, String> {
    let v: i64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number"))?;
    if !(1..=1 << 20).contains(&v) {
        return Err(format!("'{s}' must be between 1 and {}", 1 << 20));
    }
    Ok(v as u32)
}

/// `MxN` gather strata: both at least 1, `M·N` a whole number of 32-ray warps, at most 4096 rays.
fn parse_gather_error(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "'{s}' is not a relative error between 0 (off) and 1"
        )),
    }
}

fn parse_strata(s: &str) -> Result<(u32, u32), String> {
    let (m, n) = s
        .trim()
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not MxN (e.g. 8x16)"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}': '{t}' is not a whole number"))
    };
    let (m, n) = (num(m)?, num(n)?);
    let rays = m as u64 * n as u64;
    if m == 0 || n == 0 || !rays.is_multiple_of(32) || rays > 4096 {
        return Err(format!(
            "'{s}' gives {rays} rays per record: it must be a multiple of 32 (whole warps), at most 4096"
        ));
    }
    Ok((m, n))
}

/// `--cache-scale`: `auto` (0) or a whole number of pixels from 1 to 16.
fn parse_cache_scale(s: &str) -> Result<u32, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("auto") {
        return Ok(0);
    }
    match t.parse::<u32>() {
        Ok(v @ 1..=16) => Ok(v),
        _ => Err(format!(
            "'{s}' is not a cache scale: give auto or a whole number of pixels from 1 to 16"
        )),
    }
}

/// Most CPU threads accepted (each stage spawns this many).
pub const MAX_THREADS: usize = 1024;

fn parse_threads(s: &str) -> Result<usize, String> {
    let v: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number"))?;
    if v > MAX_THREADS {
        return Err(format!(
            "'{s}' must be at most {MAX_THREADS} (0 = all cores)"
        ));
    }
    Ok(v)
}

fn parse_tile(s: &str) -> Result<u32, String> {
    match s.trim() {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("tile size '{s}' must be 8 or 16")),
    }
}

/// Flags of `candela bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// OBJ scene; omit for the built-in scene.
    pub scene: Option<PathBuf>,
    /// Reference image (linear EXR), at the render size or an integer multiple of it.
    #[arg(long)]
    pub reference: PathBuf,
    /// Camera.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: Backend,
    /// Integrator: `hybrid` (irradiance cache for secondary diffuse light, the rest path
    /// traced; reaches a given error 3–20× sooner, BENCHMARKS §6) or `pt` (unbiased).
    #[arg(long, value_enum, default_value = "hybrid")]
    pub mode: Mode,
    /// Adaptive error thresholds to render at [default: 0.4,0.2,0.1,0.05,0.025,0.0125, or none
    /// when --spp is given].
    #[arg(
        long,
        value_delimiter = ',',
        value_parser = parse_pos,
        allow_negative_numbers = true
    )]
    pub thresholds: Vec<f32>,
    /// Fixed sample counts to render at (non-adaptive), e.g. 1,2,4,8.
    #[arg(long, value_delimiter = ',', value_parser = parse_spp, allow_negative_numbers = true)]
    pub spp: Vec<u32>,
    /// Seeds per point.
    #[arg(long, default_value = "1", value_parser = clap::value_parser!(u32).range(1..=1000), allow_negative_numbers = true)]
    pub seeds: u32,
    /// Samples per pixel before a tile may stop [default: 16, or --max-spp where that is
    /// smaller].
    #[arg(long = "min-spp", value_parser = parse_spp, allow_negative_numbers = true)]
    pub min_spp: Option<u32>,
    /// Samples per pixel after which a tile stops.
    #[arg(long = "max-spp", default_value = "4096", value_parser = parse_spp, allow_negative_numbers = true)]
    pub max_spp: u32,
    /// Shadow rays per path vertex [default: 1 in pt mode, 4 in hybrid mode (the paper's)].
    #[arg(long = "shadow-rays", value_parser = clap::value_parser!(u32).range(1..=32), allow_negative_numbers = true)]
    pub shadow_rays: Option<u32>,
    /// Hybrid mode: the irradiance cache's flags.
    #[command(flatten)]
    pub cache: CacheArgs,
    /// wgpu backend tuning.
    #[command(flatten)]
    pub wgpu: WgpuArgs,
    /// Time limit per point, seconds.
    #[arg(long = "time-limit", value_parser = parse_pos, allow_negative_numbers = true)]
    pub time_limit: Option<f32>,
    /// CPU threads (0 = all cores, at most 1024).
    #[arg(long, default_value = "0", value_parser = parse_threads, allow_negative_numbers = true)]
    pub threads: usize,
    /// Output prefix: writes PREFIX.csv and PREFIX.png (relMSE against time, log-log).
    #[arg(short = 'o', long = "output", default_value = "bench")]
    pub output: PathBuf,
    /// Reference timings to plot alongside (a Mitsuba baseline CSV with `variant`, `time_s`
    /// and `relmse` columns; one curve per variant).
    #[arg(long)]
    pub compare: Option<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spp_range_lowers_the_default_minimum_and_refuses_a_given_one_above_the_cap() {
        assert_eq!(spp_range(None, 4096), Ok((16, 4096)));
        assert_eq!(spp_range(None, 2), Ok((2, 2)));
        assert_eq!(spp_range(Some(1), 2), Ok((1, 2)));
        assert_eq!(spp_range(Some(2), 2), Ok((2, 2)));
        let e = spp_range(Some(64), 8).unwrap_err();
        assert!(
            e.contains("--min-spp 64") && e.contains("--max-spp 8"),
            "{e}"
        );
    }
}
