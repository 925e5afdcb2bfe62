//! The pass's path states: one lane per live path, compacted after every bounce.
//!
//! On the CPU the lanes are an array of structs (each thread walks its chunk front to back); the
//! GPU backend keeps the same fields as structure-of-arrays buffers.

use candela_core::accel::{LeafList, TraceState};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::PathState;

/// Everything one live path carries between stages (kept small: every stage streams over it).
#[derive(Clone, Copy, Debug)]
pub struct Lane {
    /// Path state.
    pub path: PathState,
    /// Current ray.
    pub ray: Ray,
    /// Its closest hit (after traversal + intersection).
    pub hit: Hit,
    /// Unoccluded shadow samples (after the shadow stage).
    pub shadow_mask: u32,
}

impl Lane {
    /// A lane for a new ray of `path`.
    pub fn new(path: PathState, ray: Ray) -> Lane {
        Lane {
            path,
            ray,
            hit: Hit::MISS,
            shadow_mask: 0,
        }
    }
}

/// Split traversal state of one lane, kept beside the lanes (not moved by compaction: it is
/// reset for every new ray).
#[derive(Clone, Copy, Debug)]
pub struct SplitState {
    /// The ray is resolved (its lane's `hit` is final).
    pub resolved: bool,
    /// State kept across traversal/intersection rounds.
    pub trace: TraceState,
    /// The leaves collected by the last traversal round.
    pub leaves: LeafList,
}

impl SplitState {
    /// Fresh state for `ray`.
    pub fn new(ray: &Ray) -> SplitState {
        SplitState {
            resolved: false,
            trace: TraceState::new(ray),
            leaves: bytemuck::Zeroable::zeroed(),
        }
    }
}

/// The lanes of one pass.
#[derive(Default)]
pub struct Wavefront {
    /// Live lanes, in slot (Morton) order.
    pub lanes: Vec<Lane>,
    /// Every path of the pass by path id, written when the path ends: radiance and cache noise
    /// ([`candela_core::integrator::PathState::result`]).
    pub results: Vec<[f32; 4]>,
    /// Split traversal state, one per live lane (valid while `split_fresh` is false).
    pub split: Vec<SplitState>,
    /// The lanes have new rays: `split` must be reset before the next traversal round.
    pub split_fresh: bool,
}

impl Wavefront {
    /// Live paths.
    pub fn len(&self) -> usize {
        self.lanes.len()
    }

    /// Stable compaction: ended paths leave their radiance in `results` and drop out; the rest
    /// keep their order (and so their coherence).
    pub fn compact(&mut self) {
        self.split_fresh = true;
        let results = &mut self.results;
        self.lanes.retain(|l| {
            if l.path.alive() {
                true
            } else {
                results[l.path.id as usize] = l.path.result();
                false
            }
        });
    }
}
