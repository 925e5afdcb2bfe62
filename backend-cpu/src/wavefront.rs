//! The pass's path states: one lane per live path, compacted after every bounce.
//!
//! On the CPU the lanes are an array of structs (each thread walks its chunk front to back); the
//! GPU backend keeps the same fields as structure-of-arrays buffers.

use candela_core::accel::{LeafList, TraceState};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::PathState;

/// Everything one live path carries between stages.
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
    /// Split traversal: the ray is resolved (its `hit` is final).
    pub resolved: bool,
    /// Split traversal: state kept across traversal/intersection rounds.
    pub trace: TraceState,
    /// Split traversal: the leaves collected by the last traversal round.
    pub leaves: LeafList,
}

impl Lane {
    /// A lane for a new ray of `path`.
    pub fn new(path: PathState, ray: Ray) -> Lane {
        Lane {
            path,
            ray,
            hit: Hit::MISS,
            shadow_mask: 0,
            resolved: false,
            trace: TraceState::new(&ray),
            leaves: bytemuck::Zeroable::zeroed(),
        }
    }
    /// Starts tracing a new ray.
    pub fn set_ray(&mut self, ray: Ray) {
        self.ray = ray;
        self.resolved = false;
        self.trace = TraceState::new(&ray);
    }
}

/// The lanes of one pass.
#[derive(Default)]
pub struct Wavefront {
    /// Live lanes, in slot (Morton) order.
    pub lanes: Vec<Lane>,
    /// Radiance of every path of the pass by path id, written when the path ends.
    pub results: Vec<[f32; 3]>,
}

impl Wavefront {
    /// Live paths.
    pub fn len(&self) -> usize {
        self.lanes.len()
    }

    /// Stable compaction: ended paths leave their radiance in `results` and drop out; the rest
    /// keep their order (and so their coherence).
    pub fn compact(&mut self) {
        let results = &mut self.results;
        self.lanes.retain(|l| {
            if l.path.alive() {
                true
            } else {
                results[l.path.id as usize] = l.path.radiance;
                false
            }
        });
    }
}
