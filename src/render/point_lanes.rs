//! A vertex's point and spot lights four at a time, in vector lanes: each light's direction,
//! distance, falloff, range window and cone at a shading point, the cosines its shading needs
//! and its shadow ray. With many lights this geometry is most of the shading, and its square
//! roots and divisions, one after another in scalar code, wait on each other.
//!
//! Each lane does what the scalar code does for one light ([`LightKind::incident`],
//! `ShadeContext::unshadowed`), operation for operation in the same order: IEEE square roots,
//! quotients, products and sums are rounded the same in a lane as alone, so every value is the
//! scalar one bit for bit. Where a squared distance leaves f32's normal range (a light within
//! ~1e-19 of a point or beyond ~1e19), [`crate::light`]'s `length` rescales; such a lane is left
//! to the scalar code ([`Lanes::regular`]).

use crate::geometry::lanes::{dot, dot_lanes};
use crate::light::LightKind;
use crate::material::Frame;
use glam::{Vec3, Vec4};

/// Lights per group: the lanes of a 128-bit vector.
const WIDTH: usize = 4;

/// Up to four point or spot lights, axis by axis. A partial group repeats its last light in
/// the unused lanes (computed, never read).
#[derive(Clone, Debug)]
pub(super) struct PointGroup {
    /// The term of each lane's light; `len` of them are used.
    pub terms: [usize; WIDTH],
    pub len: usize,
    position: [Vec4; 3],
    /// The attenuation `1/(a0 + a1·d + a2·d²)`'s coefficients.
    attenuation: [Vec4; 3],
    /// Each light's range (+∞ without one, where the window `clamp(1 − (d/r)⁴, 0, 1)` is
    /// exactly 1).
    range: Vec4,
    /// The spot lights' axes and their cones' ramps (`Cone::ramp`); the lanes that are
    /// spot lights (the others' cone factor is 1).
    axis: [Vec4; 3],
    cone: [Vec4; 2],
    spots: u32,
    /// Whether any light of the group has a range or a cone: otherwise its irradiance is the
    /// falloff alone.
    shared: bool,
}

/// One light as a group holds it.
#[derive(Clone, Copy)]
struct Punctual {
    term: usize,
    position: Vec3,
    attenuation: [f32; 3],
    range: Option<f32>,
    /// The axis and the cone's ramp (`Cone::ramp`), for a spot light.
    spot: Option<(Vec3, [f32; 2])>,
}

/// The point and spot lights of a batch, grouped, and which terms they are.
#[derive(Clone, Debug, Default)]
pub(super) struct PointLights {
    pub groups: Vec<PointGroup>,
    /// Per term: whether a group estimates it.
    pub grouped: Vec<bool>,
}

impl PointLights {
    /// The point and spot lights among `lights`, the light of each term (`None` for other
    /// terms), grouped four by four in term order.
    pub fn new(lights: &[Option<&LightKind>]) -> Self {
        let points: Vec<Punctual> = lights
            .iter()
            .enumerate()
            .filter_map(|(term, kind)| match *(*kind)? {
                LightKind::Point {
                    position,
                    attenuation,
                    range,
                } => Some(Punctual {
                    term,
                    position,
                    attenuation,
                    range,
                    spot: None,
                }),
                LightKind::Spot {
                    position,
                    direction,
                    attenuation,
                    range,
                    cone,
                } => Some(Punctual {
                    term,
                    position,
                    attenuation,
                    range,
                    spot: Some((direction, cone.ramp())),
                }),
                _ => None,
            })
            .collect();
        let mut grouped = vec![false; lights.len()];
        let groups = points
            .chunks(WIDTH)
            .map(|chunk| {
                let lane = |i: usize| chunk[i.min(chunk.len() - 1)];
                let axis = |f: &dyn Fn(usize) -> f32| Vec4::new(f(0), f(1), f(2), f(3));
                for light in chunk {
                    grouped[light.term] = true;
                }
                let spot = |i: usize| lane(i).spot.unwrap_or((Vec3::Z, [0.0; 2]));
                let spots = (0..WIDTH).fold(0, |m, i| m | (u32::from(lane(i).spot.is_some()) << i));
                PointGroup {
                    terms: std::array::from_fn(|i| lane(i).term),
                    len: chunk.len(),
                    position: [0, 1, 2].map(|a| axis(&|i| lane(i).position[a])),
                    attenuation: [0, 1, 2].map(|a| axis(&|i| lane(i).attenuation[a])),
                    range: axis(&|i| lane(i).range.unwrap_or(f32::INFINITY)),
                    axis: [0, 1, 2].map(|a| axis(&|i| spot(i).0[a])),
                    cone: [0, 1].map(|k| axis(&|i| spot(i).1[k])),
                    spots,
                    shared: chunk.iter().any(|l| l.range.is_some() || l.spot.is_some()),
                }
            })
            .collect();
        PointLights { groups, grouped }
    }
}

/// Where a shading point is, as the lanes need it.
#[derive(Clone, Copy, Debug)]
pub(super) struct PointAt {
    pub position: Vec3,
    /// Where its shadow rays start (after the offset).
    pub origin: Vec3,
    pub geometric_normal: Vec3,
    pub shading_normal: Vec3,
    /// Whether light from behind the geometric surface may arrive (a Phong-shaded mesh).
    pub smooth: bool,
}

/// What a group's lights give at one shading point, lane by lane.
pub(super) struct Lanes {
    /// The lanes whose values below are the scalar code's (both squared distances normal).
    pub regular: u32,
    /// Lanes whose light can arrive: inside a spot light's cone, in front of the geometric
    /// surface (or smooth), and at a positive cosine to the shading normal.
    pub facing: u32,
    /// `wi · n_shading`.
    pub cos_theta: [f32; WIDTH],
    /// `1/(a0 + a1·d + a2·d²)` at the light's distance d, times its range window and cone.
    pub irradiance: [f32; WIDTH],
    /// `wi` in the point's frame.
    wi_local: [Vec4; 3],
    /// The shadow ray from the origin to the light: unit direction and length.
    ray_direction: [Vec4; 3],
    pub ray_distance: [f32; WIDTH],
}

impl Lanes {
    pub fn wi_local(&self, lane: usize) -> Vec3 {
        let [x, y, z] = &self.wi_local;
        Vec3::new(x[lane], y[lane], z[lane])
    }

    pub fn ray_direction(&self, lane: usize) -> Vec3 {
        let [x, y, z] = &self.ray_direction;
        Vec3::new(x[lane], y[lane], z[lane])
    }
}

/// `x.clamp(0, 1)` lane by lane, as f32::clamp clamps (a vector max and min treat NaN
/// otherwise).
#[inline(always)]
fn unit_clamp(x: Vec4) -> Vec4 {
    Vec4::from_array(x.to_array().map(|x| x.clamp(0.0, 1.0)))
}

/// A lane mask as a vector mask.
#[inline(always)]
fn bits(mask: u32) -> glam::BVec4A {
    glam::BVec4A::new(mask & 1 != 0, mask & 2 != 0, mask & 4 != 0, mask & 8 != 0)
}

/// `|v|²` as `Vec3::length_squared`, its square root and the lanes where it is normal.
#[inline(always)]
fn length([x, y, z]: [Vec4; 3]) -> (Vec4, u32) {
    let squared = x * x + y * y + z * z;
    let normal = squared.cmpge(Vec4::splat(f32::MIN_POSITIVE)) & squared.cmplt(Vec4::INFINITY);
    let root = Vec4::from_array(squared.to_array().map(f32::sqrt));
    (root, normal.bitmask())
}

impl PointGroup {
    /// The group's lights at `point`, whose frame is `frame`.
    #[inline]
    pub fn at(&self, point: &PointAt, frame: &Frame) -> Lanes {
        let [px, py, pz] = self.position;
        // LightKind::incident: the unit direction and distance to the light, its falloff.
        let to_light = [
            px - point.position.x,
            py - point.position.y,
            pz - point.position.z,
        ];
        let (distance, first) = length(to_light);
        let wi = to_light.map(|a| a / distance);
        let [a0, a1, a2] = self.attenuation;
        let mut irradiance = Vec4::ONE / (a0 + distance * (a1 + distance * a2));
        // The share the scalar code multiplies the falloff by: `Cone::factor` (1 for a point
        // light) times `range_window` (exactly 1 without a range: d/∞ = 0).
        let mut dark = 0;
        if self.shared {
            let reach = distance / self.range;
            let q = reach * reach;
            let window = unit_clamp(Vec4::ONE - q * q);
            let cone = if self.spots != 0 {
                let [scale, offset] = self.cone;
                let t = unit_clamp(-dot_lanes(wi, self.axis) * scale - offset);
                Vec4::select(bits(self.spots), t * t, Vec4::ONE)
            } else {
                Vec4::ONE
            };
            let share = cone * window;
            // A spot light with no share sends nothing (`incident` gives `None`).
            dark = share.cmple(Vec4::ZERO).bitmask() & self.spots;
            irradiance *= share;
        }
        // ShadeContext::unshadowed: the geometric side, the cosine, the frame.
        // Light arrives where the scalar code does not turn it away: where `x <= 0` is false.
        let behind = dot(wi, point.geometric_normal).cmple(Vec4::ZERO).bitmask();
        let behind = if point.smooth { 0 } else { behind };
        let cos_theta = dot(wi, point.shading_normal);
        let grazing = cos_theta.cmple(Vec4::ZERO).bitmask();
        let wi_local = [frame.tangent, frame.bitangent, frame.normal].map(|axis| dot(wi, axis));
        // The shadow ray, from the offset origin to the light.
        let o = point.origin;
        let to_light = [px - o.x, py - o.y, pz - o.z];
        let (ray_distance, second) = length(to_light);
        Lanes {
            regular: first & second,
            facing: !(behind | grazing | dark) & 0b1111,
            cos_theta: cos_theta.to_array(),
            irradiance: irradiance.to_array(),
            wi_local,
            ray_direction: to_light.map(|a| a / ray_distance),
            ray_distance: ray_distance.to_array(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_numbers as random;
    use crate::light::{length, Cone};

    /// Every lane gives what the scalar code gives its light, bit for bit: direction, falloff,
    /// cosines, frame, the facing tests and the shadow ray; and the lanes it calls regular are
    /// exactly those whose two squared distances are normal f32s. Lights are placed at random,
    /// some behind the surface, some in its plane, some 1e-21 from the point or its shadow
    /// origin (irregular), in full and partial groups, on flat and smooth points.
    #[test]
    fn each_lane_is_the_scalar_code_bit_for_bit() {
        let mut next = random();
        let mut vector = |scale: f32| Vec3::new(next(), next(), next()) * scale;
        let (mut regular_lanes, mut irregular, mut facing, mut turned_away) = (0, 0, 0, 0);
        let (mut outside, mut spots_lit) = (0, 0);
        for round in 0..3000 {
            let position = vector(20.0) - 10.0;
            let mut geometric_normal = (vector(2.0) - 1.0 + Vec3::Y * 0.2).normalize();
            let mut shading_normal = (geometric_normal + vector(0.6) - 0.3).normalize();
            // A surface facing +y exactly, lit from its plane: the geometric test at exactly 0.
            let level = round % 7 == 3;
            if level {
                geometric_normal = Vec3::Y;
                shading_normal = Vec3::new(0.3, 1.0, 0.0).normalize();
            }
            let origin = position + geometric_normal * 1e-4;
            let frame = Frame::from_normal(shading_normal);
            let count = 1 + round % 9;
            let lights: Vec<(Vec3, [f32; 3], Option<f32>)> = (0..count)
                .map(|i| {
                    let at = match (round + i) % 11 {
                        0 => position + Vec3::splat(1e-21),
                        1 => origin + Vec3::new(1e-21, 0.0, 0.0),
                        2 if level => position + Vec3::new(3.0 + i as f32, 0.0, 1.0),
                        _ => position + vector(30.0) - 15.0,
                    };
                    let a = vector(1.0);
                    // A third with a range, some of them out of it.
                    let range = ((round + i) % 3 == 0).then_some(2.0 + a.x * 38.0);
                    (at, [a.x * 0.5, a.y * 0.3, 0.5 + a.z], range)
                })
                .collect();
            // Every other light a spot light, aimed near the point: some inside the cone, some
            // in its rim, some outside.
            let kinds: Vec<LightKind> = lights
                .iter()
                .enumerate()
                .map(|(i, &(at, attenuation, range))| {
                    if (round + i) % 2 == 0 {
                        return LightKind::Point {
                            position: at,
                            attenuation,
                            range,
                        };
                    }
                    let aim = (position - at).normalize_or(Vec3::Y);
                    let cos_outer = 0.8 + 0.15 * attenuation[0];
                    LightKind::Spot {
                        position: at,
                        direction: (aim + (vector(1.2) - 0.6)).normalize(),
                        attenuation,
                        range,
                        cone: Cone {
                            cos_inner: (cos_outer + attenuation[1] * 0.1).min(1.0),
                            cos_outer,
                        },
                    }
                })
                .collect();
            let terms: Vec<Option<&LightKind>> = kinds.iter().map(Some).collect();
            let grouped = PointLights::new(&terms);
            assert!(grouped.grouped.iter().all(|&g| g));
            let point = PointAt {
                position,
                origin,
                geometric_normal,
                shading_normal,
                smooth: round % 4 == 0,
            };
            let mut seen = 0;
            for group in &grouped.groups {
                let lanes = group.at(&point, &frame);
                for (lane, &t) in group.terms[..group.len].iter().enumerate() {
                    seen += 1;
                    let (light, ..) = lights[t];
                    let to_origin = light - origin;
                    let normal = |v: Vec3| v.length_squared().is_normal();
                    let regular = normal(light - position) && normal(to_origin);
                    assert_eq!(lanes.regular & (1 << lane) != 0, regular, "{round} {t}");
                    if !regular {
                        irregular += 1;
                        continue;
                    }
                    regular_lanes += 1;
                    // Outside a spot light's cone nothing arrives.
                    let Some(incident) = kinds[t].incident(position) else {
                        assert!(matches!(kinds[t], LightKind::Spot { .. }), "{round} {t}");
                        assert_eq!(lanes.facing & (1 << lane), 0, "{round} {t}");
                        outside += 1;
                        continue;
                    };
                    let wi = incident.wi;
                    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                    let cos = wi.dot(shading_normal);
                    assert_eq!(lanes.cos_theta[lane].to_bits(), cos.to_bits());
                    let irradiance = incident.irradiance.to_bits();
                    assert_eq!(lanes.irradiance[lane].to_bits(), irradiance);
                    assert_eq!(bits(lanes.wi_local(lane)), bits(frame.local_from_world(wi)));
                    let front = point.smooth || wi.dot(geometric_normal) > 0.0;
                    let arrives = front && cos > 0.0;
                    assert_eq!(lanes.facing & (1 << lane) != 0, arrives, "{round} {t}");
                    facing += arrives as u32;
                    let spot = matches!(kinds[t], LightKind::Spot { .. });
                    spots_lit += (spot && incident.irradiance > 0.0) as u32;
                    turned_away += !arrives as u32;
                    let distance = length(to_origin);
                    assert_eq!(lanes.ray_distance[lane].to_bits(), distance.to_bits());
                    assert_eq!(bits(lanes.ray_direction(lane)), bits(to_origin / distance));
                }
            }
            assert_eq!(seen, count, "every light in one lane");
        }
        // Each case occurs often enough to have been checked.
        assert!(
            regular_lanes > 10_000 && irregular > 1000 && facing > 3000 && turned_away > 3000,
            "{regular_lanes} {irregular} {facing} {turned_away}"
        );
        assert!(outside > 1000 && spots_lit > 1000, "{outside} {spots_lit}");
    }

    /// Only point and spot lights are grouped, in term order, four to a group.
    #[test]
    fn groups_hold_the_point_and_spot_lights() {
        let point = |x: f32, range| LightKind::Point {
            position: Vec3::new(x, 1.0, 0.0),
            attenuation: [0.0, 0.0, 1.0],
            range,
        };
        let directional = LightKind::Directional {
            direction: Vec3::NEG_Y,
        };
        let spot = LightKind::Spot {
            position: Vec3::new(3.0, 1.0, 0.0),
            direction: Vec3::NEG_Y,
            attenuation: [0.0, 0.0, 1.0],
            range: None,
            cone: Cone {
                cos_inner: 0.9,
                cos_outer: 0.8,
            },
        };
        let (a, b, c, d, e) = (
            point(0.0, None),
            point(1.0, None),
            point(2.0, Some(5.0)),
            spot,
            point(4.0, None),
        );
        let f = point(5.0, None);
        let terms = [
            Some(&a),
            None,
            Some(&b),
            Some(&directional),
            Some(&c),
            Some(&d),
            Some(&e),
            Some(&f),
        ];
        let lights = PointLights::new(&terms);
        let grouped = [true, false, true, false, true, true, true, true];
        assert_eq!(lights.grouped, grouped);
        let groups: Vec<&[usize]> = lights.groups.iter().map(|g| &g.terms[..g.len]).collect();
        assert_eq!(groups, [&[0, 2, 4, 5][..], &[6, 7][..]]);
        // A partial group's unused lanes repeat its last light.
        let second = &lights.groups[1];
        assert_eq!(second.position[0], Vec4::new(4.0, 5.0, 5.0, 5.0));
        // The share (window and cone) is formed where a light of the group has one, the cone
        // for the spot light's lane.
        assert!(lights.groups[0].shared && !second.shared);
        assert_eq!((lights.groups[0].spots, second.spots), (0b1000, 0));
        assert_eq!(
            lights.groups[0].range,
            Vec4::new(f32::INFINITY, f32::INFINITY, 5.0, f32::INFINITY)
        );
    }
}
