//! Perfect mirror (Mitsuba 3 `conductor` with `material: none`, i.e. Fresnel = 1, inside
//! `twosided`): `ω_i = reflect(ω_o, n)`, weight `Ks`. A Dirac lobe: `eval` is zero.

use glam::Vec3;

use super::BsdfSample;

/// The mirror direction on `wo`'s side, weight `albedo`; `None` for a horizontal `wo`.
pub(super) fn sample(albedo: Vec3, wo: Vec3) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: Vec3::new(-wo.x, -wo.y, wo.z),
        weight: albedo,
        pdf: 1.0,
        delta: true,
        eta: 1.0,
    })
}
