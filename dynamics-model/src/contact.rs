//! The numeric tail of every generated contact and collision algorithm, shared by all modules:
//! choose the active contacts' rows of Ω = J M⁻¹ Jᵀ and solve the small system by Cholesky, so
//! one generated function serves every active set. NR = NC × DIM rows, row r belongs to
//! contact r / DIM.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

/// Cholesky factor of Ω restricted to the active contacts' rows (identity on the others);
/// `None` if the active contacts are degenerate (Ω_A not positive definite to 1e-12 of its
/// largest diagonal entry).
pub fn masked_cholesky<const NR: usize, const NC: usize>(
    omega: &SMatrix<f64, NR, NR>,
    active: &[bool; NC],
) -> Option<Cholesky<f64, Const<NR>>> {
    let dim = NR / NC;
    let mut a = *omega;
    for r in (0..NR).filter(|&r| !active[r / dim]) {
        for k in 0..NR {
            a[(r, k)] = 0.0;
            a[(k, r)] = 0.0;
        }
        a[(r, r)] = 1.0;
    }
    let chol = Cholesky::new(a)?;
    let rows = || (0..NR).filter(|&r| active[r / dim]);
    let pivots = rows().map(|r| chol.l_dirty()[(r, r)].powi(2));
    regular_pivots(pivots, rows().map(|r| omega[(r, r)])).then_some(chol)
}

/// Zeroes the rows of inactive contacts.
pub fn mask_rows<const NR: usize, const NC: usize, const C: usize>(
    mut m: SMatrix<f64, NR, C>,
    active: &[bool; NC],
) -> SMatrix<f64, NR, C> {
    let dim = NR / NC;
    for r in 0..NR {
        if !active[r / dim] {
            m.row_mut(r).fill(0.0);
        }
    }
    m
}

/// λ = −Ω_A⁻¹ rhs_A on the rows of the active contacts (zero elsewhere); `None` if the active
/// contacts are degenerate.
pub fn solve_active<const NR: usize, const NC: usize>(
    omega: &SMatrix<f64, NR, NR>,
    rhs: &SVector<f64, NR>,
    active: &[bool; NC],
) -> Option<SVector<f64, NR>> {
    let chol = masked_cholesky(omega, active)?;
    Some(-chol.solve(&mask_rows(*rhs, active)))
}

/// Whether the Cholesky pivots Ω_jj − Σ_k L_jk² of Ω_A (before their square roots) are those
/// of a regular active set: every pivot above 1e-12 of Ω_A's largest diagonal entry (a NaN
/// pivot is not). [`masked_cholesky`] judges by it, and the generated per-active-set solves
/// call it once, at their end (a branch inside their straight-line code would also cost clippy
/// minutes).
pub fn regular_pivots(
    pivots: impl IntoIterator<Item = f64>,
    diagonal: impl IntoIterator<Item = f64>,
) -> bool {
    let scale = diagonal.into_iter().fold(0.0f64, |m, d| m.max(d.abs()));
    pivots.into_iter().all(|d| d > 1e-12 * scale)
}

/// The stacked rows as one DIM-vector per contact.
pub fn split<const NR: usize, const NC: usize, const DIM: usize>(
    lambda: &SVector<f64, NR>,
) -> [SVector<f64, DIM>; NC] {
    core::array::from_fn(|c| lambda.fixed_rows::<DIM>(c * DIM).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_active_rows_are_solved_and_a_degenerate_set_is_refused() {
        // Two planar contacts: Ω block-diagonal-ish, symmetric positive definite.
        let omega = SMatrix::<f64, 4, 4>::from_row_slice(&[
            4.0, 1.0, 0.5, 0.0, //
            1.0, 3.0, 0.0, 0.2, //
            0.5, 0.0, 2.0, 0.3, //
            0.0, 0.2, 0.3, 5.0,
        ]);
        let rhs = SVector::<f64, 4>::new(1.0, -2.0, 0.5, 3.0);
        let l = solve_active(&omega, &rhs, &[true, false]).unwrap();
        // Ω_A λ_A = −rhs_A on contact 0's rows, zero on contact 1's.
        let a = omega.fixed_view::<2, 2>(0, 0) * l.fixed_rows::<2>(0);
        assert!((a[0] + 1.0).abs() < 1e-14 && (a[1] - 2.0).abs() < 1e-14);
        assert_eq!((l[2], l[3]), (0.0, 0.0));
        let parts: [SVector<f64, 2>; 2] = split(&l);
        assert_eq!(parts[0], l.fixed_rows::<2>(0).into_owned());
        // A contact that cannot move (zero rows of J: zero rows and columns of Ω).
        let mut stuck = omega;
        stuck.row_mut(2).fill(0.0);
        stuck.column_mut(2).fill(0.0);
        assert!(solve_active(&stuck, &rhs, &[false, true]).is_none());
        assert!(solve_active(&stuck, &rhs, &[true, false]).is_some());
        // The unrolled solves' test agrees: a zero or NaN pivot, or one at round-off, is not.
        assert!(regular_pivots([4.0, 2.75], [4.0, 3.0]));
        assert!(!regular_pivots([4.0, 0.0], [4.0, 3.0]));
        assert!(!regular_pivots([4.0, 1e-13], [4.0, 3.0]));
        assert!(!regular_pivots([f64::NAN, 1.0], [4.0, 3.0]));
    }
}
