//! The hashed uniform grid (ALGORITHMS §9 "Lookup structures" (b), the recommended GPU
//! structure; the spatial hash is Teschner et al. 2003, *Optimized spatial hashing for collision
//! detection of deformable objects*, finished by a PCG round).
//!
//! There is one grid level per radius octave: level `ℓ` has cells of side `c₀·2^ℓ`, and a record
//! of influence radius `r` lives on the smallest level whose cells are at least
//! `cell_scale · r` wide, referenced in every cell its influence box overlaps (at most 2 per axis
//! for `cell_scale ≥ 2`). A query reads one cell per non-empty level.
//!
//! Cell coordinates are `floor((x − o) · (1/c))` with `1/c = (1/c₀)·2^−ℓ`: a subtraction and a
//! multiplication, both correctly rounded in IEEE and in WGSL, so a GPU finds exactly the cell the
//! CPU finds (a division would be allowed 2.5 ULP of error there and could pick a neighbour cell).
//!
//! The cells are hashed into `2^b` buckets without keys: a bucket holds the references of every
//! cell that hashes to it, de-duplicated. Each reference carries its level in its top bits
//! (`level << 27 | record`), and a query at level `ℓ` skips the others, so a record is never
//! visited twice. A colliding cell only costs a few extra weight evaluations, never a wrong
//! answer: a record with `w > 0` at `x` overlaps `x`'s cell, so it is in that cell's bucket.

use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use hashbrown::HashSet;

use super::bucket_lists::BucketLists;
use super::interpolate::{covers_with, CacheLookup, InterpParams, Selection};
use super::record::CacheRecord;
use crate::math;
use crate::sampling::rng::pcg_hash;

/// Bits of a reference that hold the record index; the level sits above them.
pub const REF_LEVEL_SHIFT: u32 = 27;
const REF_INDEX_MASK: u32 = (1 << REF_LEVEL_SHIFT) - 1;

/// Build options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HashGridParams {
    /// A record's cells are at least this many influence radii wide. Default 2 (≤ 8 cells per
    /// record; a cell then holds records from a 2×-radius neighbourhood).
    pub cell_scale: f32,
    /// Buckets per occupied cell (rounded up to a power of two). Default 2.
    pub load: f32,
}

impl Default for HashGridParams {
    fn default() -> Self {
        HashGridParams {
            cell_scale: 2.0,
            load: 2.0,
        }
    }
}

/// What a shader needs besides `cells` and `refs`. 32 bytes; WGSL:
/// `struct HashGridHeader { origin: vec4<f32>, info: vec4<u32> }`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HashGridHeader {
    /// xyz: grid origin. w: level-0 cell side `c₀` (level `ℓ`: `c₀·2^ℓ`).
    pub origin: [f32; 4],
    /// `[bucket mask (buckets − 1), bit ℓ set = level ℓ holds records, κ as f32 bits,
    /// 1/c₀ as f32 bits]`.
    pub info: [u32; 4],
}

/// The hashed multi-level grid over a record set.
#[derive(Clone, Debug, Default)]
pub struct HashGrid {
    /// Per bucket `[first, count]` into `refs`.
    pub cells: Vec<[u32; 2]>,
    /// `level << 27 | record index`, grouped by bucket, ascending within a bucket.
    pub refs: Vec<u32>,
    /// Origin, cell size, bucket mask, levels.
    pub header: HashGridHeader,
    /// The κ the grid was built for (influence radius `R/(2κ)`).
    pub kappa: f32,
}

/// `2^−level` exactly (`level ≤ 31`).
#[inline]
pub fn level_scale(level: u32) -> f32 {
    f32::from_bits((127 - level.min(31)) << 23)
}

/// The cell of `x` for the inverse cell side `inv_c` (coordinates relative to `o`).
#[inline]
fn cell_of(x: Vec3, o: Vec3, inv_c: f32) -> [i32; 3] {
    let q = (x - o) * inv_c;
    [
        math::floor(q.x) as i32,
        math::floor(q.y) as i32,
        math::floor(q.z) as i32,
    ]
}

/// Bucket of cell `(ix, iy, iz)` on level `l`.
#[inline]
pub fn bucket(ix: i32, iy: i32, iz: i32, level: u32, mask: u32) -> u32 {
    let h = (ix as u32).wrapping_mul(73_856_093)
        ^ (iy as u32).wrapping_mul(19_349_663)
        ^ (iz as u32).wrapping_mul(83_492_791)
        ^ level.wrapping_mul(2_654_435_761);
    pcg_hash(h) & mask
}

impl HashGrid {
    /// Builds the grid over `records` for influence radii `R/(2κ)`, default options.
    pub fn build(records: &[CacheRecord], kappa: f32) -> HashGrid {
        Self::build_with(records, kappa, &HashGridParams::default())
    }

    /// Builds the grid with explicit options.
    pub fn build_with(records: &[CacheRecord], kappa: f32, hp: &HashGridParams) -> HashGrid {
        assert!(records.len() < (1 << REF_LEVEL_SHIFT), "too many records");
        let scale = hp.cell_scale.max(1.0);
        // Influence radii, widened by a hair so rounding never drops a record with w > 0.
        let infl: Vec<f32> = records
            .iter()
            .map(|r| r.radius() / (2.0 * kappa) * (1.0 + 1e-5))
            .collect();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut r_min = f32::INFINITY;
        for (r, &ri) in records.iter().zip(&infl) {
            if ri > 0.0 {
                lo = lo.min(r.p() - Vec3::splat(ri));
                r_min = r_min.min(ri);
            }
        }
        if !(r_min < f32::INFINITY) {
            return HashGrid {
                cells: vec![[0, 0]],
                refs: Vec::new(),
                header: HashGridHeader {
                    origin: [0.0, 0.0, 0.0, 1.0],
                    info: [0, 0, kappa.to_bits(), 1.0f32.to_bits()],
                },
                kappa,
            };
        }
        let c0 = r_min * scale;
        let inv_c0 = 1.0 / c0;
        // (cell key, reference) pairs, in record order; key = (level, cell).
        let mut pairs: Vec<([i32; 4], u32)> = Vec::with_capacity(records.len() * 8);
        let mut level_mask = 0u32;
        for (i, (r, &ri)) in records.iter().zip(&infl).enumerate() {
            if !(ri > 0.0) {
                continue;
            }
            let mut level = 0u32;
            while level < 31 && c0 * ((1u32 << level) as f32) < scale * ri {
                level += 1;
            }
            level_mask |= 1 << level;
            let inv_c = inv_c0 * level_scale(level);
            let a = cell_of(r.p() - Vec3::splat(ri), lo, inv_c);
            let b = cell_of(r.p() + Vec3::splat(ri), lo, inv_c);
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        pairs.push((
                            [level as i32, x, y, z],
                            (level << REF_LEVEL_SHIFT) | i as u32,
                        ));
                    }
                }
            }
        }
        // Occupied cells size the table.
        let mut occupied: HashSet<[i32; 4]> = HashSet::with_capacity(pairs.len());
        occupied.extend(pairs.iter().map(|p| p.0));
        let buckets = ((occupied.len() as f32 * hp.load.max(0.25)) as usize)
            .max(1)
            .next_power_of_two();
        let mask = buckets as u32 - 1;
        // The references listed by bucket (a counting sort), then each bucket's few references
        // sorted and de-duplicated.
        let keyed: Vec<u32> = pairs
            .iter()
            .map(|(k, _)| bucket(k[1], k[2], k[3], k[0] as u32, mask))
            .collect();
        let lists = BucketLists::new(&keyed, buckets);
        let mut cells = vec![[0u32, 0u32]; buckets];
        let mut refs = Vec::with_capacity(pairs.len());
        let mut list = Vec::new();
        for (b, cell) in cells.iter_mut().enumerate() {
            list.clear();
            list.extend(lists.get(b).iter().map(|&i| pairs[i as usize].1));
            list.sort_unstable();
            let first = refs.len() as u32;
            for (k, &r) in list.iter().enumerate() {
                if k == 0 || list[k - 1] != r {
                    refs.push(r);
                }
            }
            let count = refs.len() as u32 - first;
            *cell = [if count > 0 { first } else { 0 }, count];
        }
        HashGrid {
            cells,
            refs,
            header: HashGridHeader {
                origin: [lo.x, lo.y, lo.z, c0],
                info: [mask, level_mask, kappa.to_bits(), inv_c0.to_bits()],
            },
            kappa,
        }
    }

    /// Bytes the GPU copy takes (header, buckets, references).
    pub fn bytes(&self) -> usize {
        core::mem::size_of::<HashGridHeader>() + self.cells.len() * 8 + self.refs.len() * 4
    }

    /// Calls `f` with every record index a query at `x` visits (each at most once: one cell per
    /// non-empty level, references of other levels skipped), until `f` returns `true`. Returns
    /// whether it stopped early. Both [`CacheLookup::select`] and [`CacheLookup::covers`] walk
    /// this.
    #[inline]
    pub fn candidates_until(&self, x: Vec3, mut f: impl FnMut(u32) -> bool) -> bool {
        let h = &self.header;
        let o = Vec3::new(h.origin[0], h.origin[1], h.origin[2]);
        let (mask, mut levels) = (h.info[0], h.info[1]);
        let inv_c0 = f32::from_bits(h.info[3]);
        while levels != 0 {
            let level = levels.trailing_zeros();
            levels &= levels - 1;
            let [ix, iy, iz] = cell_of(x, o, inv_c0 * level_scale(level));
            let [first, count] = self.cells[bucket(ix, iy, iz, level, mask) as usize];
            for &r in &self.refs[first as usize..(first + count) as usize] {
                if r >> REF_LEVEL_SHIFT == level && f(r & REF_INDEX_MASK) {
                    return true;
                }
            }
        }
        false
    }
}

impl CacheLookup for HashGrid {
    fn select(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        sel: &mut Selection,
    ) {
        self.candidates_until(x, |i| {
            sel.consider(records, i, x, n, p);
            false
        });
    }

    fn references(&self) -> usize {
        self.refs.len()
    }

    fn covers_hinted(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        hint: &mut u32,
    ) -> bool {
        covers_with(self, records, x, n, p, hint, |t| {
            self.candidates_until(x, |i| t.consider(records, i, x, n, p))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::interpolate::BruteForce;
    use super::super::test_util::random_set;
    use super::*;
    use crate::sampling::rng::to_unit_float;

    #[test]
    fn irradiance_hash_grid_matches_brute_force() {
        let recs = random_set(3000, 1);
        let p = InterpParams::default();
        for hp in [
            HashGridParams::default(),
            HashGridParams {
                cell_scale: 1.0,
                load: 0.5,
            },
        ] {
            let g = HashGrid::build_with(&recs, p.kappa, &hp);
            assert!(g.references() >= recs.len());
            let mut s = 77u32;
            let mut r = || {
                s = pcg_hash(s);
                to_unit_float(s)
            };
            let mut hits = 0;
            for q in 0..4000 {
                let x = Vec3::new(r() * 4.2 - 0.1, r() * 4.2 - 0.1, r() * 0.002);
                let x = match q % 3 {
                    0 => x,
                    1 => Vec3::new(x.z, x.x, x.y),
                    _ => Vec3::new(x.x, x.z, x.y),
                };
                let n = [Vec3::Z, Vec3::X, Vec3::Y][q % 3];
                let a = BruteForce.interpolate(&recs, x, n, &p);
                let b = g.interpolate(&recs, x, n, &p);
                assert_eq!(a, b, "query {q} at {x}");
                hits += (a.0 > 0.0) as u32;
                // Capped at fewer records than are in range: still identical.
                let p4 = InterpParams {
                    max_records: 4,
                    ..p
                };
                assert_eq!(
                    BruteForce.interpolate(&recs, x, n, &p4),
                    g.interpolate(&recs, x, n, &p4)
                );
            }
            assert!(hits > 3000, "{hits}");
        }
    }
}
