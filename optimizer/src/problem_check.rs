//! What an [`Nlp`] declares, checked before any iteration (IPOPT's "Invalid problem
//! definition"): an index outside the problem, a NaN bound, a lower bound above its upper one
//! would otherwise be a panic deep in the linear algebra, or a silently wrong answer.

use crate::nlp::Nlp;

/// The first thing wrong with the problem's declaration, if any.
pub(crate) fn problem_error<P: Nlp + ?Sized>(
    nlp: &P,
    bounds: (&[f64], &[f64], &[f64], &[f64]),
    x0: &[f64],
    jac: &[(usize, usize)],
) -> Option<String> {
    let (xl, xu, cl, cu) = bounds;
    let (n, m) = (xl.len(), cl.len());
    for j in 0..n {
        let name = || nlp.variable_name(j);
        if xl[j].is_nan() || xu[j].is_nan() {
            return Some(format!(
                "the bounds of {} are NaN ([{}, {}])",
                name(),
                xl[j],
                xu[j]
            ));
        }
        if xl[j] > xu[j] {
            return Some(format!(
                "{}: lower bound {} above upper bound {}",
                name(),
                xl[j],
                xu[j]
            ));
        }
        if xl[j] == f64::INFINITY || xu[j] == f64::NEG_INFINITY {
            return Some(format!(
                "{}: bounds [{}, {}] admit no value",
                name(),
                xl[j],
                xu[j]
            ));
        }
        if !x0[j].is_finite() {
            return Some(format!("the starting point's {} is {}", name(), x0[j]));
        }
    }
    for i in 0..m {
        let name = || nlp.constraint_name(i);
        if cl[i].is_nan() || cu[i].is_nan() {
            return Some(format!(
                "the bounds of {} are NaN ([{}, {}])",
                name(),
                cl[i],
                cu[i]
            ));
        }
        if cl[i] > cu[i] {
            return Some(format!(
                "{}: lower bound {} above upper bound {}",
                name(),
                cl[i],
                cu[i]
            ));
        }
    }
    if let Some((k, &(i, j))) = jac.iter().enumerate().find(|(_, &(i, j))| i >= m || j >= n) {
        return Some(format!(
            "jacobian_structure()[{k}] = ({i}, {j}) is outside the {m} × {n} Jacobian"
        ));
    }
    if let Some(h) = nlp.hessian_structure() {
        if let Some((k, &(i, j))) = h.iter().enumerate().find(|(_, &(i, j))| i >= n || j >= n) {
            return Some(format!(
                "hessian_structure()[{k}] = ({i}, {j}) is outside the {n} × {n} Hessian"
            ));
        }
        if let Some((k, &(i, j))) = h.iter().enumerate().find(|(_, &(i, j))| i < j) {
            return Some(format!(
                "hessian_structure()[{k}] = ({i}, {j}) is above the diagonal; give the lower triangle (row ≥ column)"
            ));
        }
    }
    if let Some(blocks) = nlp.hessian_blocks() {
        let mut seen = vec![false; n];
        for (b, block) in blocks.iter().enumerate() {
            for &j in block {
                if j >= n {
                    return Some(format!("hessian_blocks()[{b}] holds variable {j} of {n}"));
                }
                if seen[j] {
                    return Some(format!(
                        "hessian_blocks(): {} is in two blocks (they must be disjoint)",
                        nlp.variable_name(j)
                    ));
                }
                seen[j] = true;
            }
        }
    }
    None
}
