//! `candela trace`: closest hits of a ray file, for comparing kd-trees across backends and engines.

use std::path::Path;

use candela_core::device::{Device, TraversalMode};
use candela_core::geometry::{Hit, Ray};

use crate::args::{TraceArgs, Traversal};
use crate::scene_setup;

/// Reads a ray file (32-byte records).
pub fn read_rays(path: &Path) -> Result<Vec<Ray>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("--rays {}: {e}", path.display()))?;
    if bytes.len() % 32 != 0 {
        return Err(format!(
            "--rays {}: {} bytes is not a whole number of 32-byte ray records",
            path.display(),
            bytes.len()
        ));
    }
    Ok(bytes
        .chunks_exact(32)
        .map(|c| {
            let mut r = [0f32; 8];
            for (i, v) in r.iter_mut().enumerate() {
                *v = f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]]);
            }
            Ray::from_record(r)
        })
        .collect())
}

/// Encodes hits as 16-byte little-endian records.
pub fn encode_hits(hits: &[Hit]) -> Vec<u8> {
    let mut out = Vec::with_capacity(hits.len() * 16);
    for h in hits {
        out.extend_from_slice(&h.t.to_le_bytes());
        out.extend_from_slice(&h.triangle.to_le_bytes());
        out.extend_from_slice(&h.u.to_le_bytes());
        out.extend_from_slice(&h.v.to_le_bytes());
    }
    out
}

/// Runs `candela trace`.
pub fn run(a: TraceArgs) -> Result<(), String> {
    let rays = read_rays(&a.rays)?;
    let setup = scene_setup::load(Some(&a.scene), &Default::default(), a.threads)?;
    let mut device = crate::device_choice::open(a.backend, a.threads, &Default::default())?;
    device.load_scene(&setup.scene).map_err(|e| e.to_string())?;
    let mut hits = vec![Hit::MISS; rays.len()];
    let mode = match a.traversal {
        Traversal::Merged => TraversalMode::Merged,
        Traversal::Split => TraversalMode::Split,
    };
    let t = std::time::Instant::now();
    device
        .trace(&rays, &mut hits, mode)
        .map_err(|e| e.to_string())?;
    let secs = t.elapsed().as_secs_f64();
    let tmp = a.hits.with_extension("tmp");
    std::fs::write(&tmp, encode_hits(&hits))
        .and_then(|_| std::fs::rename(&tmp, &a.hits))
        .map_err(|e| {
            // Leave nothing behind: the temporary file may exist when the rename failed.
            let _ = std::fs::remove_file(&tmp);
            format!("--hits {}: {e}", a.hits.display())
        })?;
    let n_hit = hits.iter().filter(|h| h.is_hit()).count();
    eprintln!(
        "candela: traced {} rays ({} hits) in {:.3} s, {:.2} Mrays/s; wrote {}",
        rays.len(),
        n_hit,
        secs,
        rays.len() as f64 / secs.max(1e-9) / 1e6,
        a.hits.display()
    );
    Ok(())
}
