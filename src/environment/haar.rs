//! The orthonormal 2D Haar wavelet transform of each face of a cube vector, in the
//! **non-standard** (quadtree) decomposition: each level splits every 2×2 block into its mean
//! and three details (horizontal, vertical, diagonal), all scaled by ½, and recurses on the
//! means. Every basis function is supported on one square of the quadtree, so a sun or a shadow
//! edge touches three coefficients per level (≈ 3 log₂N per face) rather than the (log₂N)² of
//! the standard decomposition's rectangles (Stollnitz, DeRose and Salesin, "Wavelets for
//! Computer Graphics", §3; Ng, Ramamoorthi and Hanrahan 2003 use the same one). Orthonormal, so
//! `Σ a_k b_k` is the same before and after the transform: the relit pixel is the dot product
//! of transport and light in either domain.
//!
//! Layout of a transformed N×N face (row-major, (row j, column i)): the level of block size
//! `h` (h = N/2, N/4, …, 1) keeps its details at (j, i + h), (j + h, i) and (j + h, i + h) for
//! j, i < h; the face's mean times N sits at (0, 0).

/// Transforms each N×N face of `values` (6N² entries, `size` = N a power of two) in place;
/// `scratch` holds N² entries.
pub fn forward(values: &mut [[f64; 3]], size: usize, scratch: &mut Vec<[f64; 3]>) {
    check(values.len(), size);
    scratch.resize(size * size, [0.0; 3]);
    for face in values.chunks_exact_mut(size * size) {
        let mut h = size;
        while h > 1 {
            let half = h / 2;
            for j in 0..half {
                for i in 0..half {
                    let at = |r: usize, c: usize| face[r * size + c];
                    let (a, b, c, d) = (
                        at(2 * j, 2 * i),
                        at(2 * j, 2 * i + 1),
                        at(2 * j + 1, 2 * i),
                        at(2 * j + 1, 2 * i + 1),
                    );
                    for ch in 0..3 {
                        scratch[j * size + i][ch] = 0.5 * (a[ch] + b[ch] + c[ch] + d[ch]);
                        scratch[j * size + i + half][ch] = 0.5 * (a[ch] - b[ch] + c[ch] - d[ch]);
                        scratch[(j + half) * size + i][ch] = 0.5 * (a[ch] + b[ch] - c[ch] - d[ch]);
                        scratch[(j + half) * size + i + half][ch] =
                            0.5 * (a[ch] - b[ch] - c[ch] + d[ch]);
                    }
                }
            }
            for j in 0..h {
                face[j * size..j * size + h].copy_from_slice(&scratch[j * size..j * size + h]);
            }
            h = half;
        }
    }
}

/// The inverse of [`forward`] (its transpose: the transform is orthonormal).
pub fn inverse(values: &mut [[f64; 3]], size: usize, scratch: &mut Vec<[f64; 3]>) {
    check(values.len(), size);
    scratch.resize(size * size, [0.0; 3]);
    for face in values.chunks_exact_mut(size * size) {
        let mut h = 2;
        while h <= size {
            let half = h / 2;
            for j in 0..half {
                for i in 0..half {
                    let (m, x, y, z) = (
                        face[j * size + i],
                        face[j * size + i + half],
                        face[(j + half) * size + i],
                        face[(j + half) * size + i + half],
                    );
                    for ch in 0..3 {
                        scratch[2 * j * size + 2 * i][ch] = 0.5 * (m[ch] + x[ch] + y[ch] + z[ch]);
                        scratch[2 * j * size + 2 * i + 1][ch] =
                            0.5 * (m[ch] - x[ch] + y[ch] - z[ch]);
                        scratch[(2 * j + 1) * size + 2 * i][ch] =
                            0.5 * (m[ch] + x[ch] - y[ch] - z[ch]);
                        scratch[(2 * j + 1) * size + 2 * i + 1][ch] =
                            0.5 * (m[ch] - x[ch] - y[ch] + z[ch]);
                    }
                }
            }
            for j in 0..h {
                face[j * size..j * size + h].copy_from_slice(&scratch[j * size..j * size + h]);
            }
            h *= 2;
        }
    }
}

fn check(len: usize, size: usize) {
    assert!(
        size.is_power_of_two(),
        "a Haar face needs a power-of-two size, got {size}"
    );
    assert_eq!(len, 6 * size * size, "a cube vector has 6N² entries");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (0..n).map(|_| [next(), next(), next()]).collect()
    }

    /// Orthonormal: dot products (and so norms) are kept, and the inverse undoes it.
    #[test]
    fn forward_keeps_dot_products_and_inverse_undoes_it() {
        let mut scratch = Vec::new();
        for size in [1, 2, 4, 16] {
            let (a, b) = (random(6 * size * size, 1), random(6 * size * size, 2));
            let dot = |a: &[[f64; 3]], b: &[[f64; 3]]| -> f64 {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
                    .sum()
            };
            let (mut wa, mut wb) = (a.clone(), b.clone());
            forward(&mut wa, size, &mut scratch);
            forward(&mut wb, size, &mut scratch);
            assert!((dot(&wa, &wb) - dot(&a, &b)).abs() < 1e-12, "size {size}");
            inverse(&mut wa, size, &mut scratch);
            for (x, y) in wa.iter().zip(&a) {
                for c in 0..3 {
                    assert!((x[c] - y[c]).abs() < 1e-14);
                }
            }
        }
    }

    /// Known values: a constant face has only its mean (N·c at (0, 0)); one texel's unit
    /// spike has coefficient ±2^(−level) along its quadtree path and nothing elsewhere.
    #[test]
    fn a_constant_and_a_spike() {
        let size = 8;
        let mut scratch = Vec::new();
        let mut v = vec![[0.0; 3]; 6 * size * size];
        for x in &mut v[..size * size] {
            *x = [1.0, 2.0, 0.0];
        }
        forward(&mut v, size, &mut scratch);
        assert_eq!(v[0], [8.0, 16.0, 0.0]);
        assert!(v[1..].iter().all(|x| *x == [0.0; 3]));

        let mut v = vec![[0.0; 3]; 6 * size * size];
        v[size * size + 3 * size + 5] = [1.0; 3]; // face 1, row 3, column 5
        forward(&mut v, size, &mut scratch);
        let face = &v[size * size..2 * size * size];
        let nonzero: Vec<(usize, f64)> = face
            .iter()
            .enumerate()
            .filter(|(_, x)| x[0] != 0.0)
            .map(|(k, x)| (k, x[0]))
            .collect();
        // 3 levels × 3 details + the mean: 10 coefficients, of magnitude 1/2, 1/4, 1/8, 1/8.
        assert_eq!(nonzero.len(), 10, "{nonzero:?}");
        assert_eq!(face[0][0], 1.0 / 8.0);
        let magnitudes: Vec<f64> = nonzero.iter().map(|(_, x)| x.abs()).collect();
        assert_eq!(magnitudes.iter().filter(|&&m| m == 0.5).count(), 3);
        assert_eq!(magnitudes.iter().filter(|&&m| m == 0.25).count(), 3);
        assert_eq!(magnitudes.iter().filter(|&&m| m == 0.125).count(), 4);
        assert!(v[..size * size]
            .iter()
            .chain(&v[2 * size * size..])
            .all(|x| *x == [0.0; 3]));
    }
}
