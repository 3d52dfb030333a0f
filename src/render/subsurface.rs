//! The subsurface step: at a point `x_o` of a translucent surface seen along `ω_o`, one point
//! `x_i` where light enters, drawn from the dipole profile, and the weight that turns what
//! enters there into what leaves at `x_o`:
//!
//! `L_o(x_o, ω_o) = ∫ R_d(|x_i − x_o|) · F_t(ω_o)/c · [∫ F_t(ω_i)/(c·π) · L(x_i, ω_i) cosθ dω_i] dA_i`.
//!
//! The inner integral is what every term's estimator computes at `x_i` for the entry
//! pseudo-surface ([`SubsurfaceEntry`](crate::material::SubsurfaceEntry)), so each light, the
//! ambient term and every SH band carries its own subsurface light, and the basis relights
//! exactly as before. The outer one is estimated with one point per camera sample, sampled as
//! in pbrt-v3 (Pharr, Jakob, Humphreys, *Physically Based Rendering* 3rd ed., §15.4): an axis
//! (the normal with probability ½, each tangent with ¼), a colour channel (⅓ each), a radius
//! from that channel's profile and an angle; a probe segment through the sphere of radius
//! `r_max` along the axis; one of its hits on the same material, uniformly. The density of the
//! chosen point sums all axes and channels (a one-sample MIS), so the estimate is unbiased
//! for the profile cut at each channel's own `r_max`: the light beyond it (at most
//! [`TAIL`](crate::material::subsurface::TAIL) of the channel's reflectance on a flat surface)
//! is dropped.

use super::estimate::ShadeContext;
use super::path::SampleId;
use super::Stream;
use crate::geometry::turns::sin_cos_turns;
use crate::geometry::SurfaceHit;
use crate::material::{Frame, Subsurface};
use glam::Vec3;

/// Where light enters, and what it is worth at the point seen.
pub(super) struct Entry {
    pub hit: SurfaceHit,
    /// `R_d(|x_i − x_o|)·F_t(ω_o)/c / pdf(x_i)`, per channel.
    pub weight: Vec3,
}

/// The probe axes' probabilities: the normal, then the two tangents.
const AXIS_PROBABILITY: [f32; 3] = [0.5, 0.25, 0.25];

/// One entry point for the translucent hit `h` (material `s`) seen along `wo`, at the
/// `depth`-th shaded vertex of sample `id`; `None` where the probe finds no surface.
pub(super) fn sample_entry(
    context: &ShadeContext,
    id: SampleId,
    h: &SurfaceHit,
    s: &Subsurface,
    wo: Vec3,
    depth: u32,
) -> Option<Entry> {
    let sample = |stream| context.sample(id.pixel, id.index, stream, depth);
    let (u_axis, mut u_pick) = sample(Stream::SubsurfaceChoice);
    let (u_radius, u_angle) = sample(Stream::SubsurfaceRadius);
    let frame = Frame::from_normal(h.shading_normal);
    let axes = [Vec3::Z, Vec3::X, Vec3::Y].map(|a| frame.world_from_local(a));
    // The axis, then the channel from what is left of the same number.
    let (axis, u_channel) = if u_axis < 0.5 {
        (0, u_axis * 2.0)
    } else if u_axis < 0.75 {
        (1, (u_axis - 0.5) * 4.0)
    } else {
        (2, (u_axis - 0.75) * 4.0)
    };
    let channel = ((u_channel * 3.0) as usize).min(2);
    let r = s.sample_radius(channel, u_radius);
    let r_max = s.r_max();
    if r >= r_max {
        return None;
    }
    let (along, across) = (axes[axis], [axes[(axis + 1) % 3], axes[(axis + 2) % 3]]);
    let (sin, cos) = sin_cos_turns(u_angle);
    let half = (r_max * r_max - r * r).sqrt();
    let start = h.position + (across[0] * cos + across[1] * sin) * r - along * half;
    // One hit of the segment, uniformly, by reservoir sampling on a single number.
    let (mut chosen, mut found) = (None, 0u32);
    context
        .geometry
        .probe(start, along, 2.0 * half, h.material, |hit| {
            found += 1;
            let p = 1.0 / found as f32;
            if u_pick < p {
                chosen = Some(hit);
                u_pick /= p;
            } else {
                u_pick = ((u_pick - p) / (1.0 - p)).min(1.0 - f32::EPSILON);
            }
        });
    let hit = chosen?;
    let d = frame.local_from_world(hit.position - h.position);
    let n = frame.local_from_world(hit.geometric_normal);
    let projected = [
        (d.x * d.x + d.y * d.y).sqrt(),
        (d.y * d.y + d.z * d.z).sqrt(),
        (d.z * d.z + d.x * d.x).sqrt(),
    ];
    let cosines = [n.z.abs(), n.x.abs(), n.y.abs()];
    let mut pdf = 0.0;
    for a in 0..3 {
        let density: f32 = (0..3).map(|c| s.density(c, projected[a])).sum::<f32>() / 3.0;
        pdf += AXIS_PROBABILITY[a] * cosines[a] * density;
    }
    let pdf = pdf / found as f32;
    if pdf.is_nan() || pdf <= 0.0 {
        return None;
    }
    let distance = d.length();
    let profile = Vec3::new(
        s.profile(0, distance),
        s.profile(1, distance),
        s.profile(2, distance),
    );
    let exit = s.exit(wo.dot(h.shading_normal).clamp(0.0, 1.0));
    Some(Entry {
        hit,
        weight: profile * (exit / pdf),
    })
}
