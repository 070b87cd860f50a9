//! Block-tridiagonal linear systems with 6×6 blocks: the shape of a chain of rigid bodies whose
//! connectors couple only neighbours.

use nalgebra::{Matrix6, Vector6};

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
        BlockTridiagonal { diag: vec![Matrix6::zeros(); n], lower: vec![Matrix6::zeros(); n], upper: vec![Matrix6::zeros(); n] }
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
            let d_inv = schur.try_inverse()?;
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
        let negatives = factors
            .inv
            .iter()
            .map(|d| ((d + d.transpose()) * 0.5).symmetric_eigenvalues().iter().filter(|l| **l < 0.0).count())
            .sum();
        Some((factors, negatives))
    }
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
            let Some(d_inv) = schur.try_inverse() else { return false };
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

    /// Refactoring from a row gives the factors of the whole changed matrix, to the bit.
    #[test]
    fn refactoring_the_lower_rows_equals_factoring_anew() {
        let n = 7;
        let block = |i: usize, k: f64| Matrix6::from_fn(|r, c| ((r * 7 + c * 3 + i) as f64 * k).sin() + if r == c { 8.0 } else { 0.0 });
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
            let expected = 6 * (1..=n).filter(|k| a + 2.0 * b * (*k as f64 * std::f64::consts::PI / (n + 1) as f64).cos() < 0.0).count();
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
