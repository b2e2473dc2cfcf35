//! Trapezoidal collocation: x_{k+1} − x_k − h/2 (f_k + f_{k+1}) = 0 on each segment; controls at
//! the nodes only; cost by the trapezoidal rule. Global error O(h²).
use super::{Defect, SchemeTable};

pub fn table() -> SchemeTable {
    SchemeTable {
        stride: 1,
        local_times: vec![0.0],
        defects: vec![Defect {
            states: vec![(1, 1.0), (0, -1.0)],
            rates: vec![(0, -0.5), (1, -0.5)],
        }],
        quadrature: vec![(0, 0.5), (1, 0.5)],
    }
}
