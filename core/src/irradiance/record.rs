//! A cache record from one point's gather: irradiance (Ward, Rubinstein & Clear 1988), validity
//! radius (the minimum-distance estimate ALGORITHMS §9 recommends, or Ward's harmonic mean),
//! rotational and translational gradients (Ward & Heckbert 1992, *Irradiance gradients*, in the
//! corrected form of Křivánek et al., SIGGRAPH 2008 course *Practical global illumination with
//! irradiance caching*, as written out in ALGORITHMS §9), and the radius safeguards (gradient
//! limit, translational-gradient damping).

use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::placement::CachePoint;
use super::refine::paired_relative_error;
use super::stratify::Stratification;
use crate::math;
use crate::sampling::warp::Frame;
use crate::scene::lights::luminance;

/// What the device returns per gather ray. 16 bytes; WGSL: `vec4<f32>`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GatherSample {
    /// rgb: indirect radiance `L_jk` arriving at the point along the ray (the radiance leaving
    /// the first hit toward the point, *without* that hit's own emission; 0 for a ray that hits
    /// an emitter's front only through emission). w: hit distance `r_jk`, `+inf` on a miss.
    pub radiance: [f32; 4],
}

impl GatherSample {
    /// A sample of radiance `l` at hit distance `r` (`f32::INFINITY` for a miss).
    pub fn new(l: Vec3, r: f32) -> GatherSample {
        GatherSample {
            radiance: [l.x, l.y, l.z, r],
        }
    }
    /// Radiance.
    #[inline]
    pub fn l(&self) -> Vec3 {
        Vec3::new(self.radiance[0], self.radiance[1], self.radiance[2])
    }
    /// Hit distance.
    #[inline]
    pub fn r(&self) -> f32 {
        self.radiance[3]
    }
}

/// One irradiance-cache record: 9 × 16 bytes = 144 bytes (36 floats). WGSL:
/// `struct CacheRecord { position: vec4<f32>, normal: vec4<f32>, irradiance: vec4<f32>,
/// rot_grad: array<vec4<f32>, 3>, trans_grad: array<vec4<f32>, 3> }`.
///
/// Gradients are stored per colour channel (row `c` = the world-space gradient vector of channel
/// `c`), so a shader evaluates `E_c + dot(n_i × n, rot_grad[c].xyz) + dot(x − p_i,
/// trans_grad[c].xyz)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CacheRecord {
    /// xyz: record position `p_i`. w: validity radius `R_i` (world units) after every clamp; the
    /// weight vanishes at the influence radius `R_i/(2κ)`.
    pub position: [f32; 4],
    /// xyz: unit normal `n_i`. w: `R_est`, the radius estimate before the `[R⁻, R⁺]` clamp and
    /// neighbour clamping (the minimum or harmonic-mean hit distance, after the gradient limit).
    pub normal: [f32; 4],
    /// rgb: irradiance `E_i` (indirect only). w: `R⁻`, the lower radius bound (world units).
    pub irradiance: [f32; 4],
    /// Rotational gradient `∇_r E`, one row per channel (xyz). w of row 0: `R⁺` (world units);
    /// row 1: the pixel footprint; row 2: the smallest hit distance of the rays at least 10°
    /// above the horizon (`+inf` if they all missed).
    pub rot_grad: [[f32; 4]; 3],
    /// Translational gradient `∇_t E`, one row per channel (xyz, in the tangent plane). w of
    /// row 0: the relative standard error of `E`'s luminance, the gather's noise that the record
    /// freezes into every pixel it covers ([`CacheRecord::rel_std_error`]); rows 1 and 2: 0,
    /// reserved.
    pub trans_grad: [[f32; 4]; 3],
}

const _: () = assert!(core::mem::size_of::<CacheRecord>() == 144);

impl CacheRecord {
    /// Position `p_i`.
    #[inline]
    pub fn p(&self) -> Vec3 {
        Vec3::new(self.position[0], self.position[1], self.position[2])
    }
    /// Normal `n_i`.
    #[inline]
    pub fn n(&self) -> Vec3 {
        Vec3::new(self.normal[0], self.normal[1], self.normal[2])
    }
    /// Validity radius `R_i`.
    #[inline]
    pub fn radius(&self) -> f32 {
        self.position[3]
    }
    /// Irradiance `E_i`.
    #[inline]
    pub fn e(&self) -> Vec3 {
        Vec3::new(self.irradiance[0], self.irradiance[1], self.irradiance[2])
    }
    /// Row `c` of the rotational gradient.
    #[inline]
    pub fn rot(&self, c: usize) -> Vec3 {
        let r = self.rot_grad[c];
        Vec3::new(r[0], r[1], r[2])
    }
    /// Row `c` of the translational gradient.
    #[inline]
    pub fn trans(&self, c: usize) -> Vec3 {
        let r = self.trans_grad[c];
        Vec3::new(r[0], r[1], r[2])
    }
    /// Lower radius bound `R⁻`.
    #[inline]
    pub fn r_lo(&self) -> f32 {
        self.irradiance[3]
    }
    /// Upper radius bound `R⁺`.
    #[inline]
    pub fn r_hi(&self) -> f32 {
        self.rot_grad[0][3]
    }
    /// Relative standard error of the irradiance's luminance: the collapsed-strata estimate of
    /// [`super::refine::relative_standard_error`] over the merged samples of every round (0 for
    /// a record built without gathering, `+inf` where the gather cannot tell).
    #[inline]
    pub fn rel_std_error(&self) -> f32 {
        self.trans_grad[0][3]
    }
    /// A record without gradients (tests, and constant fills).
    pub fn constant(p: Vec3, n: Vec3, e: Vec3, radius: f32) -> CacheRecord {
        CacheRecord {
            position: [p.x, p.y, p.z, radius],
            normal: [n.x, n.y, n.z, radius],
            irradiance: [e.x, e.y, e.z, radius],
            rot_grad: [
                [0.0, 0.0, 0.0, radius],
                [0.0; 4],
                [0.0, 0.0, 0.0, f32::INFINITY],
            ],
            trans_grad: [[0.0; 4]; 3],
        }
    }
    /// Sets row `c` of both gradients.
    pub fn set_gradients(&mut self, c: usize, rot: Vec3, trans: Vec3) {
        self.rot_grad[c][..3].copy_from_slice(&rot.to_array());
        self.trans_grad[c][..3].copy_from_slice(&trans.to_array());
    }

    /// This record's estimate combined with `later`'s, an independent gather of the same point
    /// with the same stratification, of `rounds` and `later_rounds` rounds: irradiance and
    /// gradients become the means weighed by rounds (each is an unbiased estimate from its own
    /// rays, and the irradiance and rotational gradient are linear in them: the same as one
    /// record built from all the rays). Position, normal, the radius and its bounds stay this
    /// record's, so lookup structures built over it stay valid.
    ///
    /// The relative standard error is this record's per-round noise over all the rounds,
    /// `σ·√(rounds/(rounds + later_rounds))` relative to the merged irradiance (`+inf` if this
    /// record's is). `later`'s own estimate is not used: the collapsed-strata estimate counts
    /// the differences between neighbouring strata as noise, and over merged rounds, whose
    /// noise falls while those differences stay, it overstates the noise more the more rounds
    /// it sees.
    pub fn merged_with(&self, later: &CacheRecord, rounds: u32, later_rounds: u32) -> CacheRecord {
        let (a, b) = (rounds as f32, later_rounds as f32);
        let (wa, wb) = (a / (a + b), b / (a + b));
        let mut out = *self;
        for c in 0..3 {
            out.irradiance[c] = wa * self.irradiance[c] + wb * later.irradiance[c];
            for i in 0..3 {
                out.rot_grad[c][i] = wa * self.rot_grad[c][i] + wb * later.rot_grad[c][i];
                out.trans_grad[c][i] = wa * self.trans_grad[c][i] + wb * later.trans_grad[c][i];
            }
        }
        // The absolute luminance error per round falls as 1/√rounds; relative to the merged mean.
        let sigma = self.rel_std_error() * luminance(self.e()) * math::sqrt(wa);
        let y = luminance(out.e());
        out.trans_grad[0][3] = if !sigma.is_finite() {
            f32::INFINITY
        } else if y > 0.0 {
            sigma / y
        } else if sigma > 0.0 {
            f32::INFINITY
        } else {
            0.0
        };
        out
    }
}

/// Which hit-distance statistic gives the radius estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RadiusEstimate {
    /// The smallest hit distance among rays at least `min_elevation_deg` above the horizon
    /// (Mitsuba 0.5; ALGORITHMS §9's recommendation, more conservative).
    MinDistance,
    /// Ward's harmonic mean `M·N / Σ 1/r_jk`; misses add 0.
    HarmonicMean,
}

/// How [`build_record_with`] turns a gather into a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordParams {
    /// `R⁻` in pixel footprints. See [`super::InterpParams::radius_bounds`].
    pub r_min: f32,
    /// `R⁺` in pixel footprints.
    pub r_max: f32,
    /// The radius estimate. Default [`RadiusEstimate::MinDistance`].
    pub estimate: RadiusEstimate,
    /// Rays whose stratum centre is lower than this above the horizon are ignored by
    /// [`RadiusEstimate::MinDistance`]. Default 10°.
    pub min_elevation_deg: f32,
    /// `R ≤ E_c / |∇_t E_c|` for every channel. Default on.
    pub gradient_limit: bool,
    /// Scale `∇_t` by `min(1, r_min_hit / R⁻)`. Default on.
    pub damp_translation: bool,
}

impl Default for RecordParams {
    fn default() -> Self {
        RecordParams {
            r_min: 6.0,
            r_max: 40.0,
            estimate: RadiusEstimate::MinDistance,
            min_elevation_deg: 10.0,
            gradient_limit: true,
            damp_translation: true,
        }
    }
}

/// Builds the record of `point` from its gather, `samples[i]` being ray index `i` of `strat`
/// (directions in the frame `Frame::new(n)`), with the radius clamped to
/// `[r_min, r_max] × footprint`. The other options are [`RecordParams`]'s defaults.
pub fn build_record(
    point: &CachePoint,
    strat: &Stratification,
    samples: &[GatherSample],
    r_min: f32,
    r_max: f32,
) -> CacheRecord {
    build_record_with(
        point,
        strat,
        samples,
        &RecordParams {
            r_min,
            r_max,
            ..RecordParams::default()
        },
    )
}

/// The per-ring and per-sector constants of [`build_record_in`]: everything in a record's
/// computation that depends only on the [`Stratification`] and on
/// [`RecordParams::min_elevation_deg`], not on the point or its gather. Build it once per
/// `(Stratification, RecordParams)` and share it (immutably, across threads too) by every record
/// of a frame; [`build_record_in`] with a basis gives bit for bit the records
/// [`build_record_with`] gives.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordBasis {
    strat: Stratification,
    /// `rp.min_elevation_deg` the basis was built for (its bits; checked by [`build_record_in`]).
    min_elevation_bits: u32,
    /// Stratum `j·N + k` → the ray index whose sample lands there (the inverse of
    /// [`Stratification::stratum`]).
    ray_of: Vec<u32>,
    /// Per ring `j`.
    rings: Vec<RingBasis>,
    /// Per sector `k`.
    sectors: Vec<SectorBasis>,
}

/// Constants of ring `j` (see [`build_record_with`] for the formulas).
#[derive(Clone, Copy, Debug, PartialEq)]
struct RingBasis {
    /// `⟨tan θ⟩_j`, the stratum mean of `tan θ`.
    tan_mean: f32,
    /// `(2π/N) sin θ_j⁻ cos² θ_j⁻` (0 for `j = 0`, which has no lower neighbour).
    polar_coef: f32,
    /// `cos θ_j (cos θ_j⁻ − cos θ_j⁺)`.
    azim_num: f32,
    /// `sin θ_j`.
    sin_c: f32,
    /// Whether the ring centre is at least `min_elevation_deg` above the horizon.
    elevated: bool,
}

/// Constants of sector `k`, in the local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SectorBasis {
    /// `u_k` at `φ_k = 2π(k+½)/N`.
    u: Vec3,
    /// `t_k = z × u_k`.
    t: Vec3,
    /// `v_k⁻` at `2πk/N + 90°`.
    v: Vec3,
    /// The previous sector, `(k − 1) mod N`.
    prev: usize,
}

impl RecordBasis {
    /// The constants of `strat` and `rp.min_elevation_deg` (the other fields of `rp` do not
    /// matter here). Costs about what one [`build_record_with`] call spends on them.
    pub fn new(strat: &Stratification, rp: &RecordParams) -> RecordBasis {
        let (m, n) = (strat.m as usize, strat.n as usize);
        let mut ray_of = vec![0u32; m * n];
        for ray in 0..strat.rays() {
            let (j, k) = strat.stratum(ray);
            ray_of[j as usize * n + k as usize] = ray;
        }

        let sin2 = |x: f32| x / m as f32; // sin² of the polar angle at ring coordinate x
                                          // Mean of tan θ over ring j under the cosine density (s = sin²θ is uniform there):
                                          // `M·(G((j+1)/M) − G(j/M))`, `G(s) = ∫ sqrt(s/(1−s)) ds = asin √s − sqrt(s(1−s))`. The
                                          // centre value `tan θ_j` of ALGORITHMS §9 underestimates the grazing ring (79.8° vs a mean
                                          // of ~82.8° for M = 16), which the wall test below shows as a 14 % low ∇_r.
        let g_int = |s: f32| math::asin(math::sqrt(s)) - math::sqrt((s * (1.0 - s)).max(0.0));
        let tau_n = core::f32::consts::TAU / n as f32;
        let sin_elev = RecordBasis::sin_elevation(rp);
        let rings = (0..m)
            .map(|j| {
                let s2c = sin2(j as f32 + 0.5);
                let sin_c = math::sqrt(s2c);
                let cos_c = math::sqrt(1.0 - s2c);
                let polar_coef = if j >= 1 {
                    let s2m = sin2(j as f32);
                    tau_n * math::sqrt(s2m) * (1.0 - s2m)
                } else {
                    0.0
                };
                let cos_lo = math::sqrt(1.0 - sin2(j as f32));
                let cos_hi = math::sqrt((1.0 - sin2(j as f32 + 1.0)).max(0.0));
                RingBasis {
                    tan_mean: m as f32 * (g_int(sin2(j as f32 + 1.0)) - g_int(sin2(j as f32))),
                    polar_coef,
                    azim_num: cos_c * (cos_lo - cos_hi),
                    sin_c,
                    elevated: cos_c >= sin_elev,
                }
            })
            .collect();
        let sectors = (0..n)
            .map(|k| {
                let phi = tau_n * (k as f32 + 0.5);
                let (sp, cp) = (math::sin(phi), math::cos(phi));
                let phi_b = tau_n * k as f32;
                SectorBasis {
                    u: Vec3::new(cp, sp, 0.0),
                    t: Vec3::new(-sp, cp, 0.0),
                    v: Vec3::new(-math::sin(phi_b), math::cos(phi_b), 0.0),
                    prev: (k + n - 1) % n,
                }
            })
            .collect();
        RecordBasis {
            strat: *strat,
            min_elevation_bits: rp.min_elevation_deg.to_bits(),
            ray_of,
            rings,
            sectors,
        }
    }

    /// `sin(rp.min_elevation_deg)`: a ring whose centre has `cos θ` at least this counts for
    /// [`RadiusEstimate::MinDistance`] (a device building records computes the same value here).
    pub fn sin_elevation(rp: &RecordParams) -> f32 {
        math::sin(rp.min_elevation_deg.to_radians())
    }

    /// The stratification the basis was built for.
    #[inline]
    pub fn strat(&self) -> &Stratification {
        &self.strat
    }
}

/// [`build_record`] with every option.
///
/// * `E = π/(M·N) · Σ L_jk`.
/// * `∇_r E = π/(M·N) · Σ_k t_k Σ_j ⟨tan θ⟩_j · L_jk`, `t_k = n × u_k`, with `⟨tan θ⟩_j` the
///   stratum mean of `tan θ` (exact for jittered rays) instead of its value at the ring centre.
/// * `∇_t E = Σ_k [ u_k Σ_{j≥1} (2π/N) sin θ_j⁻ cos² θ_j⁻ / min(r_jk, r_{j−1,k}) · (L_jk − L_{j−1,k})
///   + v_k⁻ Σ_j cos θ_j (cos θ_j⁻ − cos θ_j⁺) / (sin θ_j · min(r_jk, r_{j,k−1})) · (L_jk − L_{j,k−1}) ]`
///
/// with `θ_j⁻ = asin sqrt(j/M)`, `θ_j⁺ = asin sqrt((j+1)/M)`, `θ_j = asin sqrt((j+½)/M)`,
/// `u_k` at azimuth `φ_k = 2π(k+½)/N`, `v_k⁻` at `2πk/N + 90°` (ALGORITHMS §9). A sector
/// boundary between two misses does not move (`1/∞ = 0`).
///
/// Builds a [`RecordBasis`] every call; to build many records with one stratification, make the
/// basis once and call [`build_record_in`] (same results, bit for bit).
pub fn build_record_with(
    point: &CachePoint,
    strat: &Stratification,
    samples: &[GatherSample],
    rp: &RecordParams,
) -> CacheRecord {
    build_record_in(&RecordBasis::new(strat, rp), point, samples, rp)
}

/// The hit distance of a sample as the record uses it: a zero distance would divide by zero, a
/// NaN or negative one is treated as a miss.
#[inline(always)]
fn hit_distance(s: &GatherSample) -> f32 {
    if s.r() >= 0.0 {
        s.r().max(1e-12)
    } else {
        f32::INFINITY
    }
}

/// `(R⁻, R⁺)` of a point of footprint `fp`: `rp.r_min` and `rp.r_max` footprints.
#[inline(always)]
fn radius_bounds(rp: &RecordParams, fp: f32) -> (f32, f32) {
    (rp.r_min * fp, rp.r_max * fp)
}

/// A radius estimate clamped to `[r_lo, max(r_lo, r_hi)]`, as every record is.
#[inline(always)]
fn clamp_radius(r_est: f32, r_lo: f32, r_hi: f32) -> f32 {
    r_est.clamp(r_lo, r_hi.max(r_lo))
}

/// A first-round gather ray's hit distance as its record sees it: what one round of
/// [`super::RoundMerge`] leaves of the distance `d` (`1/(1/d)`, a NaN or negative distance a
/// miss), then the floor every record puts under a distance (1e-12). The GPU's merged gather
/// takes the same steps.
#[inline]
pub fn first_round_distance(d: f32) -> f32 {
    let inv = if d >= 0.0 { 1.0 / d.max(1e-12) } else { 0.0 };
    let r = if inv > 0.0 { 1.0 / inv } else { f32::INFINITY };
    r.max(1e-12)
}

impl RecordBasis {
    /// The smallest of one point's first-round hit distances `dist` (one per ray index of
    /// [`RecordBasis::strat`], already through [`first_round_distance`]) over the rays whose
    /// ring counts for [`RadiusEstimate::MinDistance`]; `+∞` where none hit.
    pub fn min_elevated_distance(&self, dist: &[f32]) -> f32 {
        let n = self.strat.n as usize;
        let mut r_min_hit = f32::INFINITY;
        for (jk, &ray) in self.ray_of.iter().enumerate() {
            if self.rings[jk / n].elevated {
                r_min_hit = r_min_hit.min(dist[ray as usize]);
            }
        }
        r_min_hit
    }
}

/// The radius a record of `point` gets from a first round whose elevated rays' smallest hit
/// distance is `r_min_hit` ([`RecordBasis::min_elevated_distance`]), before any gradient limit
/// and neighbour clamping: [`build_record_in`]'s radius wherever the gradient limit does not cut
/// it, and never smaller. `None` unless `rp` estimates radii by [`RadiusEstimate::MinDistance`]
/// (the harmonic mean needs every distance).
pub fn probe_radius(point: &CachePoint, r_min_hit: f32, rp: &RecordParams) -> Option<f32> {
    let (r_est, r_lo, r_hi) = probe_estimate(point, r_min_hit, rp)?;
    Some(clamp_radius(r_est, r_lo, r_hi))
}

/// [`probe_radius`]'s estimate before the clamping, and `(R⁻, R⁺)`.
fn probe_estimate(
    point: &CachePoint,
    r_min_hit: f32,
    rp: &RecordParams,
) -> Option<(f32, f32, f32)> {
    if rp.estimate != RadiusEstimate::MinDistance {
        return None;
    }
    let (r_lo, r_hi) = radius_bounds(rp, point.footprint());
    let r_est = if r_min_hit < f32::INFINITY {
        r_min_hit
    } else {
        r_hi // every ray missed
    };
    Some((r_est, r_lo, r_hi))
}

/// A record that stands for `point` in a coverage test and in neighbour clamping (both read
/// only positions, normals and radii): the point's position and normal, the radius
/// [`probe_radius`] gives for `r_min_hit`, and [`build_record_in`]'s bookkeeping (`R⁻`, `R⁺`,
/// footprint, smallest hit); no irradiance and no gradients. `None` where [`probe_radius`] is.
pub fn coverage_stand_in(
    point: &CachePoint,
    r_min_hit: f32,
    rp: &RecordParams,
) -> Option<CacheRecord> {
    let (r_est, r_lo, r_hi) = probe_estimate(point, r_min_hit, rp)?;
    let radius = clamp_radius(r_est, r_lo, r_hi);
    let fp = point.footprint();
    let normal = point.n().normalize();
    let mut rec = CacheRecord {
        position: [
            point.position[0],
            point.position[1],
            point.position[2],
            radius,
        ],
        normal: [normal.x, normal.y, normal.z, r_est],
        irradiance: [0.0, 0.0, 0.0, r_lo],
        ..CacheRecord::default()
    };
    rec.rot_grad[0][3] = r_hi;
    rec.rot_grad[1][3] = fp;
    rec.rot_grad[2][3] = r_min_hit;
    Some(rec)
}

/// [`build_record_with`] on a precomputed basis: `samples[i]` is ray index `i` of
/// `basis.strat()`. Allocates nothing.
///
/// Panics unless `samples` has one sample per ray and `rp.min_elevation_deg` is the one the basis
/// was built for.
pub fn build_record_in(
    basis: &RecordBasis,
    point: &CachePoint,
    samples: &[GatherSample],
    rp: &RecordParams,
) -> CacheRecord {
    let strat = basis.strat();
    let (m, n) = (strat.m as usize, strat.n as usize);
    assert_eq!(
        samples.len(),
        m * n,
        "one gather sample per ray of the stratification"
    );
    assert_eq!(
        rp.min_elevation_deg.to_bits(),
        basis.min_elevation_bits,
        "the record basis was built for another min_elevation_deg"
    );
    let normal = point.n().normalize();
    let frame = Frame::new(normal);
    let fp = point.footprint();

    // Strata in (j, k) order.
    let ray_of = &basis.ray_of[..m * n];
    let at = |jk: usize| &samples[ray_of[jk] as usize];
    let l = |jk: usize| at(jk).l();
    let r = |jk: usize| hit_distance(at(jk));

    let inv_mn = 1.0 / (m * n) as f32;
    let pi = core::f32::consts::PI;
    let mut sum = Vec3::ZERO;
    for jk in 0..m * n {
        sum += l(jk);
    }
    let e = sum * (pi * inv_mn);

    let rings = &basis.rings[..m];
    let mut rot = [Vec3::ZERO; 3];
    let mut trans = [Vec3::ZERO; 3];
    for (k, sec) in basis.sectors[..n].iter().enumerate() {
        let km1 = sec.prev;
        let mut rot_sum = Vec3::ZERO;
        let mut polar = Vec3::ZERO;
        let mut azim = Vec3::ZERO;
        for (j, ring) in rings.iter().enumerate() {
            let (l_jk, r_jk) = (l(j * n + k), r(j * n + k));
            rot_sum += l_jk * ring.tan_mean;
            if j >= 1 {
                let d = r_jk.min(r((j - 1) * n + k));
                polar += (l_jk - l((j - 1) * n + k)) * (ring.polar_coef / d);
            }
            let d = r_jk.min(r(j * n + km1));
            azim += (l_jk - l(j * n + km1)) * (ring.azim_num / (ring.sin_c * d));
        }
        for c in 0..3 {
            rot[c] += sec.t * rot_sum[c];
            trans[c] += sec.u * polar[c] + sec.v * azim[c];
        }
    }
    for g in &mut rot {
        *g = frame.to_world(*g * (pi * inv_mn));
    }
    for g in &mut trans {
        *g = frame.to_world(*g);
    }

    // Radius estimate.
    let mut r_min_hit = f32::INFINITY;
    let mut inv_sum = 0.0f32;
    for (j, ring) in rings.iter().enumerate() {
        for k in 0..n {
            let d = r(j * n + k);
            inv_sum += 1.0 / d;
            if ring.elevated {
                r_min_hit = r_min_hit.min(d);
            }
        }
    }
    let (r_lo, r_hi) = radius_bounds(rp, fp);
    let mut r_est = match rp.estimate {
        RadiusEstimate::MinDistance => r_min_hit,
        RadiusEstimate::HarmonicMean => (m * n) as f32 / inv_sum,
    };
    if !(r_est < f32::INFINITY) {
        r_est = r_hi; // every ray missed
    }
    if rp.damp_translation && r_lo > 0.0 {
        let s = (r_min_hit / r_lo).min(1.0);
        for g in &mut trans {
            *g *= s;
        }
    }
    if rp.gradient_limit {
        for c in 0..3 {
            let g = trans[c].length();
            if g > 0.0 {
                r_est = r_est.min(e[c].max(0.0) / g);
            }
        }
    }
    let radius = clamp_radius(r_est, r_lo, r_hi);

    let mut rec = CacheRecord {
        position: [
            point.position[0],
            point.position[1],
            point.position[2],
            radius,
        ],
        normal: [normal.x, normal.y, normal.z, r_est],
        irradiance: [e.x, e.y, e.z, r_lo],
        rot_grad: [[0.0; 4]; 3],
        trans_grad: [[0.0; 4]; 3],
    };
    for c in 0..3 {
        rec.set_gradients(c, rot[c], trans[c]);
    }
    rec.rot_grad[0][3] = r_hi;
    rec.rot_grad[1][3] = fp;
    rec.rot_grad[2][3] = r_min_hit;
    rec.trans_grad[0][3] = paired_relative_error(m, n, |jk| luminance(l(jk)) as f64);
    rec
}

#[cfg(test)]
mod tests {
    use super::super::placement::POINT_QUADTREE;
    use super::super::stratify::jitter;
    use super::*;
    use alloc::vec::Vec;

    const PI: f32 = core::f32::consts::PI;

    /// The floor `z = 0` lit by a wall `x = d` (infinite in y, height `h`, radiance `lw`) under an
    /// environment of radiance `l0` at infinity.
    struct Wall {
        d: f32,
        h: f32,
        lw: Vec3,
        l0: Vec3,
    }

    impl Wall {
        fn trace(&self, o: Vec3, dir: Vec3) -> (Vec3, f32) {
            if dir.x > 0.0 {
                let t = (self.d - o.x) / dir.x;
                let z = o.z + t * dir.z;
                if (0.0..=self.h).contains(&z) {
                    return (self.lw, t);
                }
            }
            (self.l0, f32::INFINITY)
        }
        fn gather(&self, pt: &CachePoint, s: &Stratification, seed: u32) -> Vec<GatherSample> {
            (0..s.rays())
                .map(|ray| {
                    let (u1, u2) = jitter(seed, 0, ray);
                    let d = s.world_direction(pt.n(), ray, u1, u2);
                    let (l, t) = self.trace(pt.p(), d);
                    GatherSample::new(l, t)
                })
                .collect()
        }
        /// Irradiance at height 0, distance `dist` from the wall, normal +z (view factor of an
        /// infinite strip: `F = (1 − d/√(d²+h²))/2`).
        fn e_floor(&self, dist: f32) -> Vec3 {
            let f = 0.5 * (1.0 - dist / math::sqrt(dist * dist + self.h * self.h));
            (self.lw * f + self.l0 * (1.0 - f)) * PI
        }
        /// `dE/dx` moving toward the wall.
        fn de_dx(&self, dist: f32) -> Vec3 {
            let h2 = self.h * self.h;
            (self.lw - self.l0) * (PI * 0.5 * h2 / math::powf(dist * dist + h2, 1.5))
        }
        /// `dE/dδ` tilting the normal toward the wall by δ: `∫ L (ω·x̂) dω`.
        fn de_dtilt(&self, dist: f32) -> Vec3 {
            (self.lw - self.l0) * (PI * 0.5 * self.h / math::sqrt(dist * dist + self.h * self.h))
        }
    }

    fn point(p: Vec3, n: Vec3, fp: f32) -> CachePoint {
        CachePoint {
            position: [p.x, p.y, p.z, fp],
            normal: [n.x, n.y, n.z, 0.0],
            pixel: [0, 0, 0, POINT_QUADTREE],
        }
    }

    #[test]
    fn irradiance_record_constant_environment() {
        let s = Stratification::default();
        let pt = point(Vec3::new(1.0, 2.0, 3.0), Vec3::Y, 0.01);
        let l = Vec3::new(0.5, 1.0, 2.0);
        let samples = alloc::vec![GatherSample::new(l, f32::INFINITY); s.rays() as usize];
        let r = build_record(&pt, &s, &samples, 6.0, 40.0);
        assert!((r.e() - l * PI).length() < 1e-4);
        for c in 0..3 {
            assert!(r.rot(c).length() < 1e-4 && r.trans(c).length() < 1e-6);
        }
        // All misses: R = R⁺.
        assert!((r.radius() - 0.4).abs() < 1e-6);
        assert!((r.r_lo() - 0.06).abs() < 1e-7);
        assert!(bytemuck::bytes_of(&r).len() == 144);
    }

    #[test]
    fn irradiance_record_radius_estimates() {
        let s = Stratification::default();
        let pt = point(Vec3::ZERO, Vec3::Z, 0.01);
        // Every ray hits at distance 0.2 except ring 7 (15° from the horizon at most), at 0.1.
        let samples: Vec<_> = (0..s.rays())
            .map(|i| {
                let (j, _) = s.stratum(i);
                GatherSample::new(Vec3::ONE, if j == 7 { 0.1 } else { 0.2 })
            })
            .collect();
        let p = RecordParams {
            r_min: 1.0,
            r_max: 100.0,
            ..RecordParams::default()
        };
        let r = build_record_with(&pt, &s, &samples, &p);
        assert!((r.radius() - 0.1).abs() < 1e-6, "{}", r.radius());
        let r = build_record_with(
            &pt,
            &s,
            &samples,
            &RecordParams {
                min_elevation_deg: 20.0,
                ..p
            },
        );
        assert!((r.radius() - 0.2).abs() < 1e-6, "{}", r.radius());
        let r = build_record_with(
            &pt,
            &s,
            &samples,
            &RecordParams {
                estimate: RadiusEstimate::HarmonicMean,
                ..p
            },
        );
        let hm = 256.0 / (32.0 / 0.1 + 224.0 / 0.2);
        assert!((r.radius() - hm).abs() < 1e-5);
        // Clamped to [R⁻, R⁺].
        let r = build_record(&pt, &s, &samples, 50.0, 60.0);
        assert!((r.radius() - 0.5).abs() < 1e-6);
        assert!((r.normal[3] - 0.1).abs() < 1e-6);
    }

    /// ALGORITHMS §9's gradient test: tilt the record's normal toward a bright wall and move it
    /// toward the wall; the extrapolated E increases and matches the analytic E (and a fresh
    /// fine gather) to first order.
    #[test]
    fn irradiance_gradients_match_a_bright_wall() {
        let wall = Wall {
            d: 1.0,
            h: 1.0,
            lw: Vec3::new(4.0, 2.0, 1.0),
            l0: Vec3::splat(0.1),
        };
        let s = Stratification::new(16, 64).unwrap();
        let pt = point(Vec3::ZERO, Vec3::Z, 1e-3);
        let mut e_sum = Vec3::ZERO;
        let mut gt_sum = Vec3::ZERO;
        let mut gr_sum = Vec3::ZERO;
        let mut off_axis = Vec3::ZERO;
        let seeds = 16;
        for seed in 0..seeds {
            let rec = build_record_with(
                &pt,
                &s,
                &wall.gather(&pt, &s, seed),
                &RecordParams {
                    damp_translation: false,
                    ..RecordParams::default()
                },
            );
            e_sum += rec.e();
            gt_sum += Vec3::new(rec.trans(0).x, rec.trans(1).x, rec.trans(2).x);
            // Tilting n = z toward +x by δ: n_i × n = δ ŷ.
            gr_sum += Vec3::new(rec.rot(0).y, rec.rot(1).y, rec.rot(2).y);
            off_axis += Vec3::new(rec.trans(0).y, rec.rot(0).x, 0.0);
        }
        let (e, gt, gr) = (
            e_sum / seeds as f32,
            gt_sum / seeds as f32,
            gr_sum / seeds as f32,
        );
        let (e_ref, gt_ref, gr_ref) = (wall.e_floor(1.0), wall.de_dx(1.0), wall.de_dtilt(1.0));
        for c in 0..3 {
            assert!(
                (e[c] - e_ref[c]).abs() < 0.01 * e_ref[c],
                "E {e} vs {e_ref}"
            );
            assert!(
                gt[c] > 0.0 && gr[c] > 0.0,
                "gradients must point at the wall"
            );
            assert!(
                (gt[c] - gt_ref[c]).abs() < 0.1 * gt_ref[c],
                "∇t {gt} vs {gt_ref}"
            );
            assert!(
                (gr[c] - gr_ref[c]).abs() < 0.05 * gr_ref[c],
                "∇r {gr} vs {gr_ref}"
            );
        }
        // On average nothing along the wall (y), and nothing for a tilt along the wall.
        let off_axis = off_axis / seeds as f32;
        assert!(
            off_axis.abs().max_element() < 0.05 * gt_ref[0],
            "{off_axis}"
        );

        // Extrapolate one record by a small move + tilt and compare with a fresh fine gather.
        let rec = build_record(&pt, &s, &wall.gather(&pt, &s, 99), 6.0, 400.0);
        let (dx, tilt) = (0.05f32, 0.05f32);
        let n1 = Vec3::new(tilt, 0.0, 1.0).normalize();
        let x1 = Vec3::new(dx, 0.0, 0.0);
        let pred = super::super::contribution(&rec, x1, n1);
        let fine = Stratification::new(256, 1024).unwrap();
        let mut fresh = Vec3::ZERO;
        for ray in 0..fine.rays() {
            let d = fine.world_direction(n1, ray, 0.5, 0.5);
            fresh += wall.trace(x1, d).0;
        }
        fresh *= PI / fine.rays() as f32;
        for c in 0..3 {
            let dp = pred[c] - rec.e()[c];
            let df = fresh[c] - rec.e()[c];
            assert!(dp > 0.0 && df > 0.0, "E must increase: {dp} {df}");
            assert!(
                (dp - df).abs() < 0.15 * df,
                "predicted {dp} vs fresh {df} (c = {c})"
            );
        }
    }

    #[test]
    fn irradiance_gradient_limit_and_damping() {
        let wall = Wall {
            d: 0.05,
            h: 0.02,
            lw: Vec3::splat(10.0),
            l0: Vec3::ZERO,
        };
        let s = Stratification::default();
        let pt = point(Vec3::ZERO, Vec3::Z, 0.01);
        let g = wall.gather(&pt, &s, 1);
        let off = RecordParams {
            r_min: 0.0,
            r_max: 1e6,
            gradient_limit: false,
            damp_translation: false,
            ..RecordParams::default()
        };
        let a = build_record_with(&pt, &s, &g, &off);
        let b = build_record_with(
            &pt,
            &s,
            &g,
            &RecordParams {
                gradient_limit: true,
                ..off
            },
        );
        let lim = a.e()[0] / a.trans(0).length();
        assert!(lim < a.radius());
        assert!((b.radius() - lim).abs() < 1e-5 * lim);
        // Geometry closer than R⁻ (= 20 footprints = 0.2 > 0.05): ∇t shrinks by r_min/R⁻.
        let c = build_record_with(
            &pt,
            &s,
            &g,
            &RecordParams {
                r_min: 20.0,
                damp_translation: true,
                ..off
            },
        );
        let ratio = c.trans(0).length() / a.trans(0).length();
        let expect = c.rot_grad[2][3] / 0.2;
        assert!((ratio - expect).abs() < 1e-4, "{ratio} vs {expect}");
        assert!(c.radius() >= 0.2 - 1e-6);
    }

    /// The implementation before [`RecordBasis`] (every constant recomputed per record), kept
    /// verbatim as the reference [`build_record_in`] must reproduce bit for bit.
    fn reference_build_record(
        point: &CachePoint,
        strat: &Stratification,
        samples: &[GatherSample],
        rp: &RecordParams,
    ) -> CacheRecord {
        let (m, n) = (strat.m as usize, strat.n as usize);
        assert_eq!(
            samples.len(),
            m * n,
            "one gather sample per ray of the stratification"
        );
        let normal = point.n().normalize();
        let frame = Frame::new(normal);
        let fp = point.footprint();

        // Strata in (j, k) order.
        let mut l = vec![Vec3::ZERO; m * n];
        let mut r = vec![f32::INFINITY; m * n];
        for (i, s) in samples.iter().enumerate() {
            let (j, k) = strat.stratum(i as u32);
            let at = j as usize * n + k as usize;
            l[at] = s.l();
            // A zero distance would divide by zero below; a NaN one is treated as a miss.
            r[at] = if s.r() >= 0.0 {
                s.r().max(1e-12)
            } else {
                f32::INFINITY
            };
        }

        let inv_mn = 1.0 / (m * n) as f32;
        let pi = core::f32::consts::PI;
        let mut sum = Vec3::ZERO;
        for v in &l {
            sum += *v;
        }
        let e = sum * (pi * inv_mn);

        // Per-ring constants.
        let sin2 = |x: f32| x / m as f32; // sin² of the polar angle at ring coordinate x
                                          // Mean of tan θ over ring j under the cosine density (s = sin²θ is uniform there):
                                          // `M·(G((j+1)/M) − G(j/M))`, `G(s) = ∫ sqrt(s/(1−s)) ds = asin √s − sqrt(s(1−s))`. The
                                          // centre value `tan θ_j` of ALGORITHMS §9 underestimates the grazing ring (79.8° vs a mean
                                          // of ~82.8° for M = 16), which the wall test below shows as a 14 % low ∇_r.
        let g_int = |s: f32| math::asin(math::sqrt(s)) - math::sqrt((s * (1.0 - s)).max(0.0));
        let tan_mean: alloc::vec::Vec<f32> = (0..m)
            .map(|j| m as f32 * (g_int(sin2(j as f32 + 1.0)) - g_int(sin2(j as f32))))
            .collect();
        let mut rot = [Vec3::ZERO; 3];
        let mut trans = [Vec3::ZERO; 3];
        let tau_n = core::f32::consts::TAU / n as f32;
        for k in 0..n {
            let phi = tau_n * (k as f32 + 0.5);
            let (sp, cp) = (math::sin(phi), math::cos(phi));
            let u_k = Vec3::new(cp, sp, 0.0);
            let t_k = Vec3::new(-sp, cp, 0.0); // z × u_k
            let phi_b = tau_n * k as f32;
            let v_k = Vec3::new(-math::sin(phi_b), math::cos(phi_b), 0.0);
            let km1 = (k + n - 1) % n;
            let mut rot_sum = Vec3::ZERO;
            let mut polar = Vec3::ZERO;
            let mut azim = Vec3::ZERO;
            for j in 0..m {
                let s2c = sin2(j as f32 + 0.5);
                let sin_c = math::sqrt(s2c);
                let cos_c = math::sqrt(1.0 - s2c);
                rot_sum += l[j * n + k] * tan_mean[j];
                if j >= 1 {
                    let s2m = sin2(j as f32);
                    let coef = tau_n * math::sqrt(s2m) * (1.0 - s2m);
                    let d = r[j * n + k].min(r[(j - 1) * n + k]);
                    polar += (l[j * n + k] - l[(j - 1) * n + k]) * (coef / d);
                }
                let cos_lo = math::sqrt(1.0 - sin2(j as f32));
                let cos_hi = math::sqrt((1.0 - sin2(j as f32 + 1.0)).max(0.0));
                let d = r[j * n + k].min(r[j * n + km1]);
                azim += (l[j * n + k] - l[j * n + km1]) * (cos_c * (cos_lo - cos_hi) / (sin_c * d));
            }
            for c in 0..3 {
                rot[c] += t_k * rot_sum[c];
                trans[c] += u_k * polar[c] + v_k * azim[c];
            }
        }
        for g in &mut rot {
            *g = frame.to_world(*g * (pi * inv_mn));
        }
        for g in &mut trans {
            *g = frame.to_world(*g);
        }

        // Radius estimate.
        let sin_elev = RecordBasis::sin_elevation(rp);
        let mut r_min_hit = f32::INFINITY;
        let mut inv_sum = 0.0f32;
        for j in 0..m {
            let cos_c = math::sqrt(1.0 - sin2(j as f32 + 0.5));
            for k in 0..n {
                let d = r[j * n + k];
                inv_sum += 1.0 / d;
                if cos_c >= sin_elev {
                    r_min_hit = r_min_hit.min(d);
                }
            }
        }
        let r_lo = rp.r_min * fp;
        let r_hi = rp.r_max * fp;
        let mut r_est = match rp.estimate {
            RadiusEstimate::MinDistance => r_min_hit,
            RadiusEstimate::HarmonicMean => (m * n) as f32 / inv_sum,
        };
        if !(r_est < f32::INFINITY) {
            r_est = r_hi; // every ray missed
        }
        if rp.damp_translation && r_lo > 0.0 {
            let s = (r_min_hit / r_lo).min(1.0);
            for g in &mut trans {
                *g *= s;
            }
        }
        if rp.gradient_limit {
            for c in 0..3 {
                let g = trans[c].length();
                if g > 0.0 {
                    r_est = r_est.min(e[c].max(0.0) / g);
                }
            }
        }
        let radius = r_est.clamp(r_lo, r_hi.max(r_lo));

        let mut rec = CacheRecord {
            position: [
                point.position[0],
                point.position[1],
                point.position[2],
                radius,
            ],
            normal: [normal.x, normal.y, normal.z, r_est],
            irradiance: [e.x, e.y, e.z, r_lo],
            rot_grad: [[0.0; 4]; 3],
            trans_grad: [[0.0; 4]; 3],
        };
        for c in 0..3 {
            rec.set_gradients(c, rot[c], trans[c]);
        }
        rec.rot_grad[0][3] = r_hi;
        rec.rot_grad[1][3] = fp;
        rec.rot_grad[2][3] = r_min_hit;
        rec.trans_grad[0][3] = super::super::refine::relative_standard_error(samples, strat);
        rec
    }

    #[test]
    fn irradiance_record_basis_is_bit_identical() {
        use crate::sampling::rng::{pcg_hash, to_unit_float};
        let mut state = 0x5EED_u32;
        let mut next = move || {
            state = pcg_hash(state);
            to_unit_float(state)
        };
        let bits = |r: &CacheRecord| {
            bytemuck::cast_slice::<CacheRecord, u32>(core::slice::from_ref(r)).to_vec()
        };
        for (m, n) in [(16, 32), (8, 32), (3, 32), (12, 8), (1, 32)] {
            let strat = Stratification::new(m, n).unwrap();
            for rp in [
                RecordParams::default(),
                RecordParams {
                    r_min: 0.5,
                    r_max: 1e4,
                    estimate: RadiusEstimate::HarmonicMean,
                    min_elevation_deg: 25.0,
                    gradient_limit: false,
                    damp_translation: false,
                },
                RecordParams {
                    min_elevation_deg: 0.0,
                    ..RecordParams::default()
                },
            ] {
                let basis = RecordBasis::new(&strat, &rp);
                assert_eq!(basis.strat(), &strat);
                for case in 0..12 {
                    let nrm = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 3.0;
                    let p = Vec3::new(next(), next(), next()) * 10.0 - 5.0;
                    let pt = point(p, nrm, 1e-3 + next() * 0.05);
                    let samples: Vec<_> = (0..strat.rays())
                        .map(|_| {
                            let l = Vec3::new(next(), next(), next()) * 4.0;
                            let u = next();
                            let r = match case {
                                0 => f32::INFINITY, // all misses
                                _ if u < 0.2 => f32::INFINITY,
                                _ if u < 0.23 => f32::NAN,
                                _ if u < 0.25 => 0.0,
                                _ if u < 0.26 => -1.0,
                                _ => 1e-3 + next() * 5.0,
                            };
                            GatherSample::new(l, r)
                        })
                        .collect();
                    let want = reference_build_record(&pt, &strat, &samples, &rp);
                    let with = build_record_with(&pt, &strat, &samples, &rp);
                    let shared = build_record_in(&basis, &pt, &samples, &rp);
                    assert_eq!(bits(&with), bits(&want), "{m}×{n} case {case}: {rp:?}");
                    assert_eq!(bits(&shared), bits(&want), "{m}×{n} case {case}: {rp:?}");
                }
            }
        }
    }

    #[test]
    fn merged_records_equal_the_record_of_all_rays() {
        use crate::sampling::rng::{pcg_hash, to_unit_float};
        let mut state = 0xD1CE_u32;
        let mut next = move || {
            state = pcg_hash(state);
            to_unit_float(state)
        };
        let strat = Stratification::default();
        let rp = RecordParams {
            gradient_limit: false,
            ..RecordParams::default()
        };
        let pt = point(Vec3::new(0.5, -1.0, 2.0), Vec3::new(0.2, 0.3, 1.0), 0.01);
        // Three rounds of the same rays' distances (a fixed scene) with independent radiance.
        let dist: Vec<f32> = (0..strat.rays()).map(|_| 0.05 + next() * 3.0).collect();
        let round = |next: &mut dyn FnMut() -> f32| -> Vec<GatherSample> {
            dist.iter()
                .map(|&r| GatherSample::new(Vec3::new(next(), next(), next()) * 2.0, r))
                .collect()
        };
        let rounds: Vec<Vec<GatherSample>> = (0..3).map(|_| round(&mut next)).collect();
        let first = build_record_with(&pt, &strat, &rounds[0], &rp);
        let later_samples: Vec<GatherSample> = (0..strat.rays() as usize)
            .map(|i| GatherSample::new((rounds[1][i].l() + rounds[2][i].l()) * 0.5, dist[i]))
            .collect();
        let all: Vec<GatherSample> = (0..strat.rays() as usize)
            .map(|i| {
                let l = (rounds[0][i].l() + rounds[1][i].l() + rounds[2][i].l()) / 3.0;
                GatherSample::new(l, dist[i])
            })
            .collect();
        let later = build_record_with(&pt, &strat, &later_samples, &rp);
        let whole = build_record_with(&pt, &strat, &all, &rp);
        let merged = first.merged_with(&later, 1, 2);
        // With the same distances every estimate is linear in the radiance.
        assert!((merged.e() - whole.e()).length() < 1e-5 * whole.e().length());
        for c in 0..3 {
            assert!((merged.rot(c) - whole.rot(c)).length() < 1e-4 * (1.0 + whole.rot(c).length()));
            assert!(
                (merged.trans(c) - whole.trans(c)).length()
                    < 1e-4 * (1.0 + whole.trans(c).length())
            );
        }
        // Geometry and radius stay the first record's.
        assert_eq!(merged.position, first.position);
        assert_eq!(merged.normal, first.normal);
        assert_eq!(merged.irradiance[3], first.irradiance[3]);
        assert_eq!(merged.rot_grad[0][3], first.rot_grad[0][3]);
        // The first round's noise over three rounds.
        let s1 = first.rel_std_error() * luminance(first.e());
        let want = s1 / math::sqrt(3.0) / luminance(merged.e());
        assert!(
            (merged.rel_std_error() - want).abs() < 1e-6 * want.max(1.0),
            "{want}"
        );
        assert!(merged.rel_std_error() < first.rel_std_error());
        // A first estimate that cannot tell its error leaves the merge's unknown too.
        let mut blind = first;
        blind.trans_grad[0][3] = f32::INFINITY;
        assert_eq!(
            blind.merged_with(&later, 1, 2).rel_std_error(),
            f32::INFINITY
        );
    }
}
