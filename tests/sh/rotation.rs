//! Rotation: agreement with projecting the rotated map, the group's properties, the
//! contract's +x → −z example, and rotated deltas to order 30.

use super::*;

#[test]
fn rotating_then_projecting_equals_projecting_then_rotating() {
    let f = known(4, 23);
    let r = rotation_from_axis_angle(Vec3::new(1.0, 2.0, -0.5), 57.0);
    let inverse = r.transpose();
    let turned_map = LatLong::from_fn(512, 256, |d| f.eval(inverse * d)); // g(ω) = f(R⁻¹ω)
    let projected_then_rotated =
        ShRgb::project(&LatLong::from_fn(512, 256, |d| f.eval(d)), 4).rotated(r);
    let rotated_then_projected = ShRgb::project(&turned_map, 4);
    let exact = f.rotated(r);
    check_projection(&rotated_then_projected, &exact, 256, "rotated map");
    // Rotating f's projection rotates its quadrature error E_f with an orthogonal D^l: each
    // coefficient moves by at most the band norm of E_f (+ the residual); compare with g's.
    for l in 0..=4 {
        let e_f: Vec<Vec3> = (l * l..(l + 1) * (l + 1))
            .map(|k| (midpoint_error(&f, k, 256).abs() + PROJECTION_RESIDUAL).as_vec3())
            .collect();
        for k in l * l..(l + 1) * (l + 1) {
            let bound = norm(&e_f)
                + midpoint_error(&exact, k, 256).abs().max_element()
                + PROJECTION_RESIDUAL;
            let diff = (projected_then_rotated.coefficients[k]
                - rotated_then_projected.coefficients[k])
                .abs()
                .max_element() as f64;
            assert!(diff <= bound, "coefficient {k}: {diff} > {bound}");
        }
    }
}

#[test]
fn rotation_preserves_band_energy() {
    // D^l is orthogonal to ~1e-13 (unit test), so the energy changes only by rounding each
    // rotated coefficient to f32: relative ≤ 2U + U² ≈ 1.2e-7; assert 1e-6.
    let f = known(10, 3);
    let mut rng = Rng(99);
    for _ in 0..5 {
        let axis = rng.unit().as_vec3();
        let g = f.rotated(rotation_from_axis_angle(axis, (360.0 * rng.next()) as f32));
        for l in 0..=10 {
            let (before, after) = (f.band_energy(l).as_dvec3(), g.band_energy(l).as_dvec3());
            assert!(
                ((after - before) / before).abs().max_element() < 1e-6,
                "band {l}: {before} → {after}"
            );
        }
    }
}

#[test]
fn composing_two_rotations_equals_rotating_by_their_product() {
    // R₁R₂ in f32 has entries off by ≤ 3U (unit rows and columns), ‖ΔR‖_F ≤ 9U, so the
    // rotation differs by an angle ≤ 9U; D^l's generators have norm l, so band l moves by
    // ≤ 9U·l·‖c_l‖; three f32 roundings of the outputs add ≤ 3U·‖c_l‖.
    let f = known(12, 8);
    let (r1, r2) = (
        rotation_from_axis_angle(Vec3::new(0.2, 1.0, 0.3), 33.0),
        rotation_from_axis_angle(Vec3::new(-1.0, 0.1, 0.4), 141.0),
    );
    let (twice, once) = (f.rotated(r2).rotated(r1), f.rotated(r1 * r2));
    for l in 0..=12 {
        let diff: Vec<Vec3> = band(&twice.coefficients, l)
            .iter()
            .zip(band(&once.coefficients, l))
            .map(|(a, b)| *a - *b)
            .collect();
        let bound = (9.0 * U * l as f64 + 3.0 * U) * norm(band(&f.coefficients, l));
        assert!(norm(&diff) <= bound, "band {l}: {} > {bound}", norm(&diff));
    }
}

#[test]
fn a_whole_turn_about_any_axis_is_the_identity() {
    let f = known(10, 17);
    let mut rng = Rng(4);
    let axes = [
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        rng.unit().as_vec3(),
        rng.unit().as_vec3(),
    ];
    for axis in axes {
        // rotation_from_axis_angle reduces 360° to 0° exactly: D^l = I to f64 rounding, so
        // each coefficient comes back rounded to itself.
        let same = f.rotated(rotation_from_axis_angle(axis, 360.0));
        assert!(
            max_diff(&same.coefficients, &f.coefficients) <= 0.0,
            "axis {axis}"
        );
        // Through f32 radians, 2π rounds up by δ = 1.75e-7: band l turns by ≤ l·δ, plus the
        // f32 entries (≤ √3U) and the output rounding (U): (l(δ + 2U) + U)·‖c_l‖.
        let same = f.rotated(Mat3::from_axis_angle(
            axis.normalize(),
            std::f32::consts::TAU,
        ));
        let delta = std::f32::consts::TAU as f64 - 2.0 * PI;
        for l in 0..=10 {
            let diff: Vec<Vec3> = band(&same.coefficients, l)
                .iter()
                .zip(band(&f.coefficients, l))
                .map(|(a, b)| *a - *b)
                .collect();
            let bound = (l as f64 * (delta + 2.0 * U) + U) * norm(band(&f.coefficients, l));
            assert!(
                norm(&diff) <= bound,
                "axis {axis}, band {l}: {} > {bound}",
                norm(&diff)
            );
        }
    }
}

#[test]
fn light_from_plus_x_turned_90_degrees_about_y_comes_from_minus_z() {
    let r = rotation_from_axis_angle(Vec3::Y, 90.0);
    let mut x = ShRgb::zero(1);
    x.coefficients[index(1, 1)] = Vec3::ONE; // 0.488603 x
    let turned = x.rotated(r);
    let mut minus_z = ShRgb::zero(1);
    minus_z.coefficients[index(1, 0)] = -Vec3::ONE; // −0.488603 z

    // cos 90° in f64 is 6e-17, not 0: that and f32 rounding are ≤ 1e-7.
    assert!(
        max_diff(&turned.coefficients, &minus_z.coefficients) < 1e-7,
        "{:?}",
        turned.coefficients
    );
    // A delta-like lobe: the order-8 truncated delta at +x has coefficients Y_lm(+x); turned,
    // it must be the truncated delta at −z, whose peak is there (U·‖Y‖ ≤ 1e-7 per value).
    let lobe = ShRgb {
        order: 8,
        coefficients: eval(8, Vec3::X).into_iter().map(Vec3::splat).collect(),
    };
    let turned = lobe.rotated(r);
    let want: Vec<Vec3> = eval(8, -Vec3::Z).into_iter().map(Vec3::splat).collect();
    assert!(max_diff(&turned.coefficients, &want) < 1e-6);
    let peak = turned.eval(-Vec3::Z).x;
    assert!([Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z]
        .iter()
        .all(|d| turned.eval(*d).x < 0.5 * peak));
}

#[test]
fn a_rotated_delta_is_the_delta_at_the_rotated_direction_to_order_30() {
    // c = Y(d₀) turned by R must be Y(R d₀). The f32 entries of R (≤ √3U each way between R and
    // its nearest rotation) move R d₀ by an angle ≤ 4U, and band l's vector Y_l moves at rate
    // √(l(l+1))·‖Y_l‖ (addition theorem for ∇Y); input and output rounding add 2U·‖Y_l‖.
    let order = 30;
    let mut rng = Rng(31);
    for _ in 0..4 {
        let d0 = rng.unit();
        let r = rotation_from_axis_angle(rng.unit().as_vec3(), (360.0 * rng.next()) as f32);
        let mut y = vec![0.0; coefficient_count(order)];
        eval_into_f64(order, d0, &mut y);
        let delta = ShRgb {
            order,
            coefficients: y.iter().map(|v| Vec3::splat(*v as f32)).collect(),
        };
        eval_into_f64(order, (r.as_dmat3() * d0).normalize(), &mut y);
        let turned = delta.rotated(r);
        for l in 0..=order {
            let diff: Vec<Vec3> = (l * l..(l + 1) * (l + 1))
                .map(|k| turned.coefficients[k] - Vec3::splat(y[k] as f32))
                .collect();
            let norm_l = ((2 * l + 1) as f64 / (4.0 * PI)).sqrt();
            let bound = (((l * (l + 1)) as f64).sqrt() * 4.0 * U + 3.0 * U) * norm_l * 3f64.sqrt();
            assert!(
                norm(&diff) <= bound,
                "d0 {d0}, band {l}: {} > {bound}",
                norm(&diff)
            );
        }
    }
}

#[test]
fn apply_variants_and_quaternions_agree() {
    // Same matrices, same f64 sums: bit-identical. Mat3 → Quat → Mat3 in f32 moves R by
    // ≲ 10U in angle, so band l by ≤ 10U·l·‖c_l‖ ≤ 4e-6 at l = 6 (‖c_l‖ < 1); assert 1e-5.
    let f = known(6, 40);
    let r = rotation_from_axis_angle(Vec3::new(0.5, -1.0, 2.0), 200.0);
    let rotation = ShRotation::new(r, 6);
    let copied = rotation.apply(&f.coefficients);
    let mut in_place = f.coefficients.clone();
    rotation.apply_in_place(&mut in_place);
    let mut into = vec![Vec3::ZERO; f.coefficients.len()];
    rotation.apply_into(&f.coefficients, &mut into);
    assert_eq!((&copied, &copied), (&in_place, &into));
    assert_eq!(copied, f.rotated(r).coefficients);
    // Fewer bands than the rotation holds: the leading bands, unchanged.
    assert_eq!(rotation.apply(&f.coefficients[..9]), copied[..9]);
    let quat = ShRotation::from_quat(glam::Quat::from_mat3(&r), 6).apply(&f.coefficients);
    assert!(max_diff(&quat, &copied) < 1e-5, "{quat:?}");
}

/// Yaw, pitch and roll turn about +y, +x and +z, right-handedly, roll first: the contract's
/// examples, each exact to f32 rounding of cos/sin (a few ulps of 1).
#[test]
fn yaw_pitch_roll_turn_about_y_x_and_z() {
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-6;
    let r = rotation_from_yaw_pitch_roll(90.0, 0.0, 0.0);
    assert!(
        close(r * Vec3::X, -Vec3::Z),
        "yaw: +x → −z (as axis +y, 90°)"
    );
    assert!(
        close(
            rotation_from_yaw_pitch_roll(0.0, 90.0, 0.0) * Vec3::Y,
            Vec3::Z
        ),
        "pitch: +y → +z"
    );
    assert!(
        close(
            rotation_from_yaw_pitch_roll(0.0, 0.0, 90.0) * Vec3::X,
            Vec3::Y
        ),
        "roll: +x → +y"
    );
    // Roll first: +x rolls onto +y, which pitch 90° takes to +z, which yaw 90° takes to +x.
    let all = rotation_from_yaw_pitch_roll(90.0, 90.0, 90.0);
    assert!(close(all * Vec3::X, Vec3::X), "{}", all * Vec3::X);
    // A yaw alone is the axis-angle rotation about +y bit for bit (the other two factors are
    // the identity in f64).
    for degrees in [-170.0, -33.3, 0.0, 12.5, 90.0, 359.0] {
        assert_eq!(
            rotation_from_yaw_pitch_roll(degrees, 0.0, 0.0),
            rotation_from_axis_angle(Vec3::Y, degrees)
        );
    }
}

/// `yaw_pitch_roll` inverts `rotation_from_yaw_pitch_roll` away from gimbal lock, and at
/// pitch ±90° gives angles that rebuild the same matrix.
#[test]
fn yaw_pitch_roll_recovers_the_angles() {
    let mut rng = 0x9e37_79b9_u32;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 17;
        rng ^= rng << 5;
        rng as f32 / u32::MAX as f32
    };
    for _ in 0..500 {
        let angles = [
            360.0 * next() - 180.0,
            178.0 * next() - 89.0,
            360.0 * next() - 180.0,
        ];
        let r = rotation_from_yaw_pitch_roll(angles[0], angles[1], angles[2]);
        let back = yaw_pitch_roll(r);
        // The matrix is f32 (entries within ~6e-8 of the true ones); the angles come from
        // asin/atan2 of them, which amplify by at most 1/cos(pitch) ≤ 1/cos(89°) ≈ 57:
        // 6e-8 · 57 rad ≈ 2e-4°, bounded here by 1e-3°.
        for (b, a) in back.iter().zip(angles) {
            let d = (b - a + 540.0).rem_euclid(360.0) - 180.0;
            assert!(d.abs() < 1e-3, "{angles:?} → {back:?}");
        }
    }
    for (yaw, pitch, roll) in [(30.0, 90.0, 20.0), (-45.0, -90.0, 10.0)] {
        let r = rotation_from_yaw_pitch_roll(yaw, pitch, roll);
        let [a, b, c] = yaw_pitch_roll(r);
        let again = rotation_from_yaw_pitch_roll(a, b, c);
        let worst = (again - r)
            .to_cols_array()
            .iter()
            .fold(0f32, |m, v| m.max(v.abs()));
        assert!(worst < 1e-5, "gimbal lock {yaw} {pitch} {roll}: {worst}");
    }
}
