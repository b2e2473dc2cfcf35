//! Hermite–Simpson collocation in separated form (as DIRCOL): on each segment of length h the
//! state is the cubic Hermite interpolant of (x_k, f_k) and (x_{k+1}, f_{k+1}); its midpoint value
//! x_m is a variable, with control u_m, and two defects per segment hold:
//!
//! ```text
//!   Hermite:  x_m − ½(x_k + x_{k+1}) − h/8 (f_k − f_{k+1}) = 0
//!   Simpson:  x_{k+1} − x_k − h/6 (f_k + 4 f_m + f_{k+1}) = 0
//! ```
//!
//! Local error O(h⁵), global O(h⁴); the cost uses Simpson's rule, h/6 (L_k + 4 L_m + L_{k+1}).
use super::{Defect, SchemeTable};

pub fn table() -> SchemeTable {
    SchemeTable {
        stride: 2,
        local_times: vec![0.0, 0.5],
        defects: vec![
            Defect {
                states: vec![(1, 1.0), (0, -0.5), (2, -0.5)],
                rates: vec![(0, -1.0 / 8.0), (2, 1.0 / 8.0)],
            },
            Defect {
                states: vec![(2, 1.0), (0, -1.0)],
                rates: vec![(0, -1.0 / 6.0), (1, -4.0 / 6.0), (2, -1.0 / 6.0)],
            },
        ],
        quadrature: vec![(0, 1.0 / 6.0), (1, 4.0 / 6.0), (2, 1.0 / 6.0)],
    }
}
