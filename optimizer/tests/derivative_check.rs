//! The derivative checker finds planted errors by name and passes correct derivatives.
mod common;

use optimizer::derivative_check::{check_derivatives, DerivativeCheckOptions, Quantity};
use optimizer::{EvalError, EvalResult, Nlp};

/// hs071 with its exact derivatives, optionally corrupted in one place each.
struct Corrupted {
    inner: common::Dense,
    grad: bool,
    jac: bool,
    hess: bool,
    drop_entry: bool,
}

impl Nlp for Corrupted {
    crate::forward_declaration!();
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        self.inner.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.inner.gradient(x, g)?;
        if self.grad {
            g[2] *= 1.01;
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        self.inner.constraints(x, c)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.jacobian_structure();
        if self.drop_entry {
            s.retain(|&e| e != (1, 3));
        }
        s
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> EvalResult {
        let mut full = vec![0.0; self.inner.jacobian_structure().len()];
        self.inner.jacobian_values(x, &mut full)?;
        if self.drop_entry {
            full.remove(7); // row 1, column 3 of the dense 2×4 pattern
        }
        v.copy_from_slice(&full);
        if self.jac {
            v[1] += 0.5; // row 0, column 1
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.inner.hessian_structure()
    }
    fn hessian_values(&self, x: &[f64], s: f64, y: &[f64], v: &mut [f64]) -> EvalResult {
        self.inner.hessian_values(x, s, y, v)?;
        if self.hess {
            v[4] -= 0.3; // (2, 1)
        }
        Ok(())
    }
    fn variable_name(&self, j: usize) -> String {
        ["x1", "x2", "x3", "x4"][j].to_string()
    }
    fn constraint_name(&self, i: usize) -> String {
        ["sphere", "product"][i].to_string()
    }
}

fn hs071() -> common::Dense {
    common::hs::all()
        .into_iter()
        .find(|p| p.name == "hs071")
        .unwrap()
}

#[test]
fn exact_derivatives_pass_on_every_hs_problem() {
    for p in common::hs::all() {
        let r = check_derivatives(&p, &p.x0, &DerivativeCheckOptions::default()).unwrap();
        assert!(r.passed(), "{}: {r}", p.name);
        assert!(r.entries_checked >= p.x0.len());
    }
}

#[test]
fn planted_first_order_errors_are_named() {
    let x = [1.5, 4.0, 3.5, 1.2];
    let c = Corrupted {
        inner: hs071(),
        grad: true,
        jac: true,
        hess: false,
        drop_entry: true,
    };
    let opts = DerivativeCheckOptions {
        second_order: false,
        ..Default::default()
    };
    let r = check_derivatives(&c, &x, &opts).unwrap();
    let text = r.to_string();
    let names: Vec<(Quantity, &str)> = r
        .wrong
        .iter()
        .map(|w| (w.quantity, w.name.as_str()))
        .collect();
    assert!(names.contains(&(Quantity::Gradient, "∂f/∂x3")), "{text}");
    assert!(
        names.contains(&(Quantity::Jacobian, "∂sphere/∂x2")),
        "{text}"
    );
    assert!(
        r.wrong
            .iter()
            .any(|w| w.name == "∂product/∂x4" && !w.in_structure),
        "{text}"
    );
    assert!(text.contains("not in the declared structure"));
    assert_eq!(r.wrong.len(), 3, "nothing else is flagged:\n{text}");
}

#[test]
fn planted_hessian_error_is_named() {
    // The second-order test differentiates the user's first derivatives, so they are correct here.
    let x = [1.5, 4.0, 3.5, 1.2];
    let c = Corrupted {
        inner: hs071(),
        grad: false,
        jac: false,
        hess: true,
        drop_entry: false,
    };
    let r = check_derivatives(&c, &x, &DerivativeCheckOptions::default()).unwrap();
    let text = r.to_string();
    let names: Vec<&str> = r.wrong.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["∂²L/∂x3∂x2", "∂²L/∂x2∂x3"], "{text}");
    assert!(r
        .wrong
        .iter()
        .all(|w| w.quantity == Quantity::Hessian
            && (w.user - w.finite_difference + 0.3).abs() < 1e-5));
}
