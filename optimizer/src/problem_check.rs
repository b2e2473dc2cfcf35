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
        if let Some(e) = bounds_error(|| nlp.variable_name(j), xl[j], xu[j]) {
            return Some(e);
        }
        if xl[j] == f64::INFINITY || xu[j] == f64::NEG_INFINITY {
            return Some(format!(
                "{}: bounds [{}, {}] admit no value",
                nlp.variable_name(j),
                xl[j],
                xu[j]
            ));
        }
        if !x0[j].is_finite() {
            return Some(format!(
                "the starting point's {} is {}",
                nlp.variable_name(j),
                x0[j]
            ));
        }
    }
    if let Some(e) = (0..m).find_map(|i| bounds_error(|| nlp.constraint_name(i), cl[i], cu[i])) {
        return Some(e);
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

/// A NaN or crossed pair of bounds of a variable or row (named only when it is wrong: names
/// are formatted on demand, and a transcription has thousands).
fn bounds_error(name: impl Fn() -> String, lo: f64, hi: f64) -> Option<String> {
    if lo.is_nan() || hi.is_nan() {
        Some(format!("the bounds of {} are NaN ([{lo}, {hi}])", name()))
    } else if lo > hi {
        Some(format!(
            "{}: lower bound {lo} above upper bound {hi}",
            name()
        ))
    } else {
        None
    }
}
