//! Block-tridiagonal linear systems with 6×6 blocks: the shape of a chain of rigid bodies whose
//! connectors couple only neighbours.

use nalgebra::{Matrix3, Matrix6, Vector6};

/// A block-tridiagonal matrix: `diag[i]` = block (i, i), `lower[i]` = block (i, i-1) (unused at 0),
/// `upper[i]` = block (i, i+1) (unused at the last row).
#[derive(Debug, Clone, Default)]
pub struct BlockTridiagonal {
    pub diag: Vec<Matrix6<f64>>,
    pub lower: Vec<Matrix6<f64>>,
    pub upper: Vec<Matrix6<f64>>,
}

impl BlockTridiagonal {
    pub fn zeros(n: usize) -> Self {
        BlockTridiagonal {
            diag: vec![Matrix6::zeros(); n],
            lower: vec![Matrix6::zeros(); n],
            upper: vec![Matrix6::zeros(); n],
        }
    }

    pub fn len(&self) -> usize {
        self.diag.len()
    }

    pub fn is_empty(&self) -> bool {
        self.diag.is_empty()
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[Vector6<f64>], y: &mut [Vector6<f64>]) {
        let n = self.len();
        for i in 0..n {
            let mut acc = self.diag[i] * x[i];
            if i > 0 {
                acc += self.lower[i] * x[i - 1];
            }
            if i + 1 < n {
                acc += self.upper[i] * x[i + 1];
            }
            y[i] = acc;
        }
    }

    /// Block LU (Thomas) factorisation with the inverted Schur complements stored, so a solve is
    /// matrix-vector products only. Returns None if a pivot block is singular.
    pub fn factor(&self) -> Option<BlockFactorization> {
        let n = self.len();
        let mut inv = Vec::with_capacity(n);
        let mut g = Vec::with_capacity(n);
        for i in 0..n {
            let schur = if i == 0 { self.diag[0] } else { self.diag[i] - self.lower[i] * g[i - 1] };
            let d_inv = invert_pivot(&schur)?;
            if i + 1 < n {
                g.push(d_inv * self.upper[i]);
            } else {
                g.push(Matrix6::zeros());
            }
            inv.push(d_inv);
        }
        Some(BlockFactorization { inv, g, lower: self.lower.clone() })
    }

    /// As [`Self::factor`], with the number of negative eigenvalues of the matrix when it is symmetric
    /// (Sylvester's law of inertia: block elimination is a congruence, so the matrix has as many
    /// negative eigenvalues as its Schur pivot blocks together; the pivots' symmetric parts are taken,
    /// for a matrix symmetric only up to finite-difference noise).
    pub fn factor_with_inertia(&self) -> Option<(BlockFactorization, usize)> {
        let factors = self.factor()?;
        // The inverse of a pivot block has the same inertia as the block.
        let negatives = factors.inv.iter().map(|d| negative_eigenvalues(&((d + d.transpose()) * 0.5))).sum();
        Some((factors, negatives))
    }
}

/// How many eigenvalues of the symmetric `m` are negative: the signs of an unpivoted LDLᵀ's pivots where
/// their signs can be trusted (Sylvester's law of inertia), else the eigenvalues, which cost far more.
fn negative_eigenvalues(m: &Matrix6<f64>) -> usize {
    ldlt_negative_pivots(m).unwrap_or_else(|| m.symmetric_eigenvalues().iter().filter(|l| **l < 0.0).count())
}

/// The negative pivots of an unpivoted LDLᵀ of the symmetric `m` (its lower triangle read), or None where
/// a pivot is under 1e-6 of the largest entry left in its Schur complement, so its sign may be noise.
fn ldlt_negative_pivots(m: &Matrix6<f64>) -> Option<usize> {
    let mut a = *m;
    let mut negatives = 0;
    for k in 0..6 {
        let remaining =
            (k..6).flat_map(|i| (k..=i).map(move |j| (i, j))).fold(0.0f64, |x, (i, j)| x.max(a[(i, j)].abs()));
        let pivot = a[(k, k)];
        if !(pivot.abs() > 1e-6 * remaining) {
            return None;
        }
        negatives += usize::from(pivot < 0.0);
        for i in k + 1..6 {
            let l = a[(i, k)] / pivot;
            for j in k + 1..=i {
                a[(i, j)] -= l * a[(j, k)];
            }
        }
    }
    Some(negatives)
}

/// A pivot block's inverse: from its 3×3 blocks where they are well conditioned, else nalgebra's
/// pivoted LU. Factor and refactor share it, so a refactor from row 0 is a factor's arithmetic.
fn invert_pivot(m: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    inverse_by_blocks(m).or_else(|| m.try_inverse())
}

/// The inverse of a 6×6 matrix [A B; C D] (3×3 blocks) through the Schur complement S = D − C A⁻¹ B:
/// [A⁻¹ + A⁻¹B S⁻¹ C A⁻¹, −A⁻¹B S⁻¹; −S⁻¹ C A⁻¹, S⁻¹], or None where A or S is close to singular
/// (|det| under 1e-9 of the cube of its largest entry) or the result is not finite.
///
/// Why: the general 6×6 inverse (an LU with partial pivoting, then six triangular solves) divides 51
/// times and branches on every pivot search, a visible share of a coupled step's time
/// (docs/performance.md#block-tridiagonal-pivots), for the pipeline's pivot blocks, whose translational
/// block A is mass plus spring stiffness, positive definite and never near singular. This takes two
/// closed-form 3×3 inverses (a division each) and seven 3×3 products. Without pivoting, a block that is
/// near singular where the whole is not would lose digits; the determinant test sends those (a static
/// solver's indefinite stiffness, say) to the pivoted inverse.
fn inverse_by_blocks(m: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let a: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let b: Matrix3<f64> = m.fixed_view::<3, 3>(0, 3).into_owned();
    let c: Matrix3<f64> = m.fixed_view::<3, 3>(3, 0).into_owned();
    let d: Matrix3<f64> = m.fixed_view::<3, 3>(3, 3).into_owned();
    let a_inv = well_conditioned_inverse(&a)?;
    let a_inv_b = a_inv * b;
    let c_a_inv = c * a_inv;
    let s_inv = well_conditioned_inverse(&(d - c * a_inv_b))?;
    let upper_right = -(a_inv_b * s_inv);
    let lower_left = -(s_inv * c_a_inv);
    let upper_left = a_inv - upper_right * c_a_inv;
    let mut inverse = Matrix6::zeros();
    inverse.fixed_view_mut::<3, 3>(0, 0).copy_from(&upper_left);
    inverse.fixed_view_mut::<3, 3>(0, 3).copy_from(&upper_right);
    inverse.fixed_view_mut::<3, 3>(3, 0).copy_from(&lower_left);
    inverse.fixed_view_mut::<3, 3>(3, 3).copy_from(&s_inv);
    inverse.iter().all(|x| x.is_finite()).then_some(inverse)
}

/// A 3×3 inverse by cofactors and one reciprocal of the determinant, or None when |det| is under 1e-9
/// of the cube of the largest entry.
fn well_conditioned_inverse(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let scale = m.amax();
    // Column j of the adjugate is the cross product of the other two rows: adj = [r1×r2, r2×r0, r0×r1]ᵀ.
    let (r0, r1, r2) = (m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose());
    let (c0, c1, c2) = (r1.cross(&r2), r2.cross(&r0), r0.cross(&r1));
    let det = r0.dot(&c0);
    if !(det.abs() > 1e-9 * scale * scale * scale) {
        return None;
    }
    Some(Matrix3::from_columns(&[c0, c1, c2]) * (1.0 / det))
}

#[derive(Debug, Clone)]
pub struct BlockFactorization {
    inv: Vec<Matrix6<f64>>,
    g: Vec<Matrix6<f64>>,
    lower: Vec<Matrix6<f64>>,
}

impl BlockFactorization {
    /// Refactors after the rows from `first` on changed (`a`'s rows before `first` are not read, and
    /// must be those factored before): block elimination runs top down, so the pivots above `first` stand.
    /// Returns false, leaving the factors unusable, if a pivot block is singular.
    pub fn refactor_from(&mut self, a: &BlockTridiagonal, first: usize) -> bool {
        let n = self.inv.len();
        debug_assert_eq!(a.len(), n);
        for i in first..n {
            let schur = if i == 0 { a.diag[0] } else { a.diag[i] - a.lower[i] * self.g[i - 1] };
            let Some(d_inv) = invert_pivot(&schur) else { return false };
            self.g[i] = if i + 1 < n { d_inv * a.upper[i] } else { Matrix6::zeros() };
            self.inv[i] = d_inv;
            self.lower[i] = a.lower[i];
        }
        true
    }

    /// Solves A x = b in place (b becomes x).
    pub fn solve_in_place(&self, b: &mut [Vector6<f64>]) {
        let n = self.inv.len();
        for i in 0..n {
            let r = if i == 0 { b[0] } else { b[i] - self.lower[i] * b[i - 1] };
            b[i] = self.inv[i] * r;
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let next = b[i + 1];
            b[i] -= self.g[i] * next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The LDLᵀ pivots' signs count the negative eigenvalues as the eigenvalues do, on random symmetric
    /// matrices shaped as the static solves' pivots (a stiff translational block, rotations four to eight
    /// orders softer, a weak coupling; every inertia), and most of them take the LDLᵀ path, not the
    /// fallback; on fully mixed ones of widely spread scales the answer is the same whichever path.
    #[test]
    fn ldlt_pivot_signs_count_the_negative_eigenvalues() {
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let eigen_count = |m: &Matrix6<f64>| m.symmetric_eigenvalues().iter().filter(|l| **l < 0.0).count();
        let mut on_ldlt = 0;
        for case in 0..2000 {
            let mut block = |scale: f64| {
                let q = Matrix3::from_fn(|_, _| uniform()).qr().q();
                let d = nalgebra::Vector3::from_fn(|_, _| {
                    let magnitude = scale * 10f64.powf(2.0 * uniform());
                    if uniform() < (case % 5) as f64 / 4.0 - 0.5 {
                        -magnitude
                    } else {
                        magnitude
                    }
                });
                q * Matrix3::from_diagonal(&d) * q.transpose()
            };
            let (a, d) = (block(1e6), block(1.0));
            let coupling = Matrix3::from_fn(|_, _| uniform()) * 10.0;
            let mut m = Matrix6::zeros();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
            m.fixed_view_mut::<3, 3>(3, 3).copy_from(&d);
            m.fixed_view_mut::<3, 3>(0, 3).copy_from(&coupling);
            m.fixed_view_mut::<3, 3>(3, 0).copy_from(&coupling.transpose());
            if let Some(n) = ldlt_negative_pivots(&m) {
                on_ldlt += 1;
                assert_eq!(n, eigen_count(&m), "case {case}");
            }
        }
        assert!(on_ldlt >= 1800, "only {on_ldlt} of 2000 took the LDLᵀ path");
        for case in 0..2000 {
            let q = Matrix6::from_fn(|_, _| uniform()).qr().q();
            let eigen = Vector6::from_fn(|i, _| {
                let magnitude = 10f64.powf(4.0 * uniform()) * if i < 3 { 1e4 } else { 1.0 };
                if uniform() < (case % 7) as f64 / 6.0 - 0.5 {
                    -magnitude
                } else {
                    magnitude
                }
            });
            let m = q * Matrix6::from_diagonal(&eigen) * q.transpose();
            let m = (m + m.transpose()) * 0.5;
            assert_eq!(negative_eigenvalues(&m), eigen_count(&m), "mixed case {case}");
        }
        let singular = Matrix6::from_diagonal(&Vector6::new(1.0, 0.0, -1.0, 2.0, 3.0, -4.0));
        assert_eq!(ldlt_negative_pivots(&singular), None);
        assert_eq!(negative_eigenvalues(&singular), 2);
    }

    /// The inverse by blocks against nalgebra's pivoted LU, on matrices shaped as the pipeline's pivots
    /// (a stiff, positive translational block; rotational rows four orders softer; coupling between them)
    /// and on general ones with a well-conditioned leading block: M M⁻¹ = I to 1e-12 of M's scale times
    /// its inverse's (the residual bound of any backward-stable inverse, with room for the conditioning of
    /// these matrices, under 1e6); and None where the leading block is singular.
    #[test]
    fn inverse_by_blocks_matches_the_pivoted_inverse() {
        for seed in 0..200 {
            let entry = |r: usize, c: usize| ((r * 13 + c * 7 + seed * 31) as f64 * 0.37).sin();
            let mut m = Matrix6::from_fn(entry);
            if seed % 2 == 0 {
                for k in 0..3 {
                    m[(k, k)] += 3e6;
                    m[(k + 3, k + 3)] += 2e2 + 50.0 * k as f64;
                }
                m.fixed_view_mut::<3, 3>(0, 3).scale_mut(1e3);
                m.fixed_view_mut::<3, 3>(3, 0).scale_mut(1e3);
            } else {
                for k in 0..6 {
                    m[(k, k)] += 4.0;
                }
            }
            let blocks = inverse_by_blocks(&m).expect("well conditioned");
            let pivoted = m.try_inverse().expect("invertible");
            let residual = (m * blocks - Matrix6::identity()).amax();
            let bound = 1e-12 * m.amax() * pivoted.amax();
            assert!(residual < bound, "seed {seed}: |M M⁻¹ − I| = {residual:e}, bound {bound:e}");
            assert!((blocks - pivoted).amax() < 1e-10 * pivoted.amax(), "seed {seed}");
        }
        let mut singular_leading = Matrix6::identity();
        singular_leading[(0, 0)] = 0.0;
        singular_leading[(0, 3)] = 1.0;
        singular_leading[(3, 0)] = 1.0;
        assert!(inverse_by_blocks(&singular_leading).is_none());
        // The pivoted fallback still inverts it.
        let inverse = invert_pivot(&singular_leading).expect("invertible as a whole");
        assert!((singular_leading * inverse - Matrix6::identity()).amax() < 1e-15);
    }

    /// Refactoring from a row gives the factors of the whole changed matrix, to the bit.
    #[test]
    fn refactoring_the_lower_rows_equals_factoring_anew() {
        let n = 7;
        let block = |i: usize, k: f64| {
            Matrix6::from_fn(|r, c| ((r * 7 + c * 3 + i) as f64 * k).sin() + if r == c { 8.0 } else { 0.0 })
        };
        let mut a = BlockTridiagonal::zeros(n);
        for i in 0..n {
            a.diag[i] = block(i, 0.3);
            a.lower[i] = block(i, 0.7) * 0.2;
            a.upper[i] = block(i, 1.1) * 0.2;
        }
        let mut factors = a.factor().unwrap();
        for i in 4..n {
            a.diag[i] = block(i, 0.9);
            a.lower[i] = block(i, 1.3) * 0.2;
            a.upper[i] = block(i, 1.7) * 0.2;
        }
        assert!(factors.refactor_from(&a, 4));
        let fresh = a.factor().unwrap();
        let rhs: Vec<Vector6<f64>> = (0..n).map(|i| Vector6::from_fn(|r, _| (i * 6 + r) as f64)).collect();
        let (mut x, mut y) = (rhs.clone(), rhs);
        factors.solve_in_place(&mut x);
        fresh.solve_in_place(&mut y);
        assert_eq!(x, y);
    }

    /// Inertia against closed forms: a chain of n blocks a I on the diagonal and b I beside it has the
    /// eigenvalues a + 2 b cos(k π / (n + 1)), k = 1..n, each six times over.
    #[test]
    fn counts_the_negative_eigenvalues_of_a_symmetric_chain() {
        let n = 5;
        for (a, b) in [(3.0, 1.0), (1.0, 0.9), (-0.5, 0.2), (0.3, -2.0)] {
            let mut m = BlockTridiagonal::zeros(n);
            for i in 0..n {
                m.diag[i] = Matrix6::identity() * a;
                m.lower[i] = Matrix6::identity() * b;
                m.upper[i] = Matrix6::identity() * b;
            }
            let expected = 6
                * (1..=n)
                    .filter(|k| a + 2.0 * b * (*k as f64 * std::f64::consts::PI / (n + 1) as f64).cos() < 0.0)
                    .count();
            let (_, negatives) = m.factor_with_inertia().unwrap();
            assert_eq!(negatives, expected, "a {a}, b {b}");
        }
    }

    #[test]
    fn solves_a_random_diagonally_dominant_system() {
        let n = 7;
        let mut a = BlockTridiagonal::zeros(n);
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..n {
            a.diag[i] = Matrix6::from_fn(|_, _| rnd()) + Matrix6::identity() * 8.0;
            a.lower[i] = Matrix6::from_fn(|_, _| rnd());
            a.upper[i] = Matrix6::from_fn(|_, _| rnd());
        }
        let x: Vec<Vector6<f64>> = (0..n).map(|_| Vector6::from_fn(|_, _| rnd())).collect();
        let mut b = vec![Vector6::zeros(); n];
        a.mul_vec(&x, &mut b);
        a.factor().unwrap().solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).amax() < 1e-12);
        }
    }
}
