//! Generated first derivatives: each function builds the value and differentiates the DAG
//! ([`crate::derivative`]) in the same graph, so value and derivative share all common work.
//!
//! The contact and collision algorithms end in a small numeric solve Ω_A λ = −r_A over the active
//! rows. Their derivatives follow from the implicit function theorem with λ held as an input:
//! for F(x, λ) = Ω(x) λ + r(x) and G(x, λ) = q̈_f(x) + M⁻¹Jᵀ(x) λ the generated code gives
//! ∂F/∂x and ∂G/∂x; then dλ/dx = −Ω_A⁻¹ (∂F/∂x)_A and dq̈/dx = ∂G/∂x + M⁻¹Jᵀ dλ/dx.

use crate::algorithms::{aba, aba_derivatives, contact, kinematics, rnea_derivatives};
use crate::derivative::jacobian;
use crate::emit::matrix_let;
use crate::expr::Expr;
use crate::model::Model;
use crate::spec::{inputs, vector_ctor, FnSpec};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// `let name = <rows×cols matrix>` from row-major outputs.
fn mat(
    name: &str,
    rows: usize,
    cols: usize,
    r: TokenStream,
    c: TokenStream,
    outs: &[TokenStream],
    zero: &[bool],
) -> TokenStream {
    let id = format_ident!("{}", name);
    matrix_let(
        &id,
        quote! { nalgebra::SMatrix::<f64, #r, #c> },
        rows,
        cols,
        outs,
        zero,
    )
}

/// Row-major blocks of a Jacobian `jac[i][j]` split by variable groups of `nq` columns.
fn blocks(jac: &[Vec<Expr>], groups: usize, nq: usize) -> Vec<Expr> {
    let mut out = Vec::new();
    for g in 0..groups {
        for row in jac {
            out.extend_from_slice(&row[g * nq..(g + 1) * nq]);
        }
    }
    out
}

/// How `aba_derivatives` (and the contact and impulse partials) are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DerivativeAlgorithm {
    /// [`DerivativeAlgorithm::Unrolled`] up to [`FORWARD_MODE_UP_TO`] dofs,
    /// [`DerivativeAlgorithm::RneaMinv`] beyond.
    Auto,
    /// Symbolic forward-mode tangents of ABA itself (and of the contact and impulse
    /// algorithms): straight-line code whose size grows with nq × the ABA.
    ForwardMode,
    /// Carpentier & Mansard (RSS 2018): ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at q̈, ∂q̈/∂τ = M⁻¹.
    /// The generated `aba_derivatives` computes M (CRBA), its leaves-first LᵀDL (a tree's
    /// zeros stay zero), q̈, M⁻¹ and the joint terms of ∂RNEA (the world-frame recursion of
    /// [`crate::algorithms::rnea_derivatives`]) straight-line; then, vectorised at run time,
    /// ∂RNEA's pairwise dot products as two thin matrix products, and −M⁻¹ ∂RNEA. Beyond
    /// [`crate::algorithms::aba_derivatives::UNROLLED_INVERSE_UP_TO`] it calls the generated
    /// `aba`, `mass_matrix` and `rnea_derivatives` and inverts M by a vectorised Cholesky.
    RneaMinv,
    /// The same identities as one straight-line function
    /// ([`crate::algorithms::aba_derivatives`]): CRBA, an unrolled LDLᵀ of M, q̈ from it, ∂RNEA
    /// and M⁻¹, sharing the kinematics and trigonometry (the five-link biped: about 2× faster
    /// than forward mode), then the two products with M⁻¹ column by column in the body's
    /// vectors (`Width::minus_column`). Its dense products grow as nq³; the contact and impulse
    /// partials are forward-mode tangents, as in [`DerivativeAlgorithm::ForwardMode`].
    Unrolled,
}

/// [`DerivativeAlgorithm::Auto`] generates whole (unrolled) derivatives up to this many dofs.
pub const FORWARD_MODE_UP_TO: usize = 8;

impl DerivativeAlgorithm {
    /// Whether the model's derivatives are generated whole, the contact and impulse partials
    /// as forward-mode tangents (not composed from calls to M⁻¹ and ∂RNEA).
    pub fn forward_mode(self, nq: usize) -> bool {
        match self {
            DerivativeAlgorithm::Auto => nq <= FORWARD_MODE_UP_TO,
            DerivativeAlgorithm::ForwardMode | DerivativeAlgorithm::Unrolled => true,
            DerivativeAlgorithm::RneaMinv => false,
        }
    }

    /// Whether `aba_derivatives` is the unrolled −M⁻¹ ∂RNEA.
    pub fn unrolled(self, nq: usize) -> bool {
        match self {
            DerivativeAlgorithm::Auto => nq <= FORWARD_MODE_UP_TO,
            DerivativeAlgorithm::Unrolled => true,
            DerivativeAlgorithm::ForwardMode | DerivativeAlgorithm::RneaMinv => false,
        }
    }
}

pub(crate) fn specs(model: &Model, algorithm: DerivativeAlgorithm) -> Vec<FnSpec> {
    let nq = model.nq;
    let nc = model.contacts.len();
    let nr = nc * model.contact_dim();
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let mut specs = Vec::new();

    let m = model.clone();
    specs.push(FnSpec {
        name: "rnea_derivatives".into(),
        doc: " ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics τ = RNEA(q, q̇, q̈) at fixed q̈ (∂τ/∂q̈ is M), as Pinocchio's `computeRNEADerivatives`: world-frame composites, two dot products per joint pair.".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("qdd", vq.clone())],
        ret: quote! { (nalgebra::SMatrix<f64, NQ, NQ>, nalgebra::SMatrix<f64, NQ, NQ>) },
        build: Box::new(move || {
            let (q, qd, qdd) = (inputs(&m, "q"), inputs(&m, "qd"), inputs(&m, "qdd"));
            let fr = kinematics::frames(&m, &q);
            let (dq, dqd) = rnea_derivatives::rnea_derivatives(&m, &fr, &qd, &qdd, true);
            dq.into_iter().chain(dqd).flatten().collect()
        }),
        finish: Box::new(move |outs, zero| {
            let s = nq * nq;
            let dq = mat("dq", nq, nq, quote! { NQ }, quote! { NQ }, &outs[..s], &zero[..s]);
            let dqd = mat("dqd", nq, nq, quote! { NQ }, quote! { NQ }, &outs[s..2 * s], &zero[s..2 * s]);
            quote! { #dq #dqd (dq, dqd) }
        }),
    });

    let m = model.clone();
    let unrolled = algorithm.unrolled(nq);
    if algorithm.forward_mode(nq) {
        specs.push(FnSpec {
        name: "aba_derivatives".into(),
        doc: if unrolled {
            " Forward dynamics and its exact Jacobians ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (= M⁻¹) by Carpentier & Mansard's identities, one pass: M by CRBA and an unrolled LDLᵀ, q̈ = M⁻¹(τ − h), ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at q̈.".into()
        } else {
            " Forward dynamics and its exact Jacobians ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (= M⁻¹), sharing one evaluation (forward-mode tangents of ABA).".into()
        },
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone())],
        ret: quote! { AbaDerivatives },
        build: Box::new(move || {
            let (q, qd, tau) = (inputs(&m, "q"), inputs(&m, "qd"), inputs(&m, "tau"));
            let fr = kinematics::frames(&m, &q);
            if unrolled {
                let p = aba_derivatives::partials(&m, &fr, &qd, &tau);
                let mut out = p.qdd;
                out.extend([p.minv, p.rq, p.rqd].into_iter().flatten().flatten());
                return out;
            }
            let art = aba::articulated(&m, &fr).coupled(&m, &fr);
            let qdd = aba::aba(&m, &fr, &art, &qd, &tau);
            let vars: Vec<Expr> = q.iter().chain(&qd).chain(&tau).copied().collect();
            let jac = jacobian(&qdd, &vars);
            let mut out = qdd;
            out.extend(blocks(&jac, 3, m.nq));
            out
        }),
        finish: Box::new(move |outs, zero| {
            let qdd = vector_ctor(quote! { NQ }, &outs[..nq]);
            let s = nq * nq;
            let (a, b, c) = (nq, nq + s, nq + 2 * s);
            let [one, two, three] = [a, b, c].map(|o| (&outs[o..o + s], &zero[o..o + s]));
            if unrolled {
                // outputs: q̈, M⁻¹, ∂RNEA/∂q, ∂RNEA/∂q̇ (row-major); −M⁻¹ ∂RNEA column by
                // column in the body's vectors, on the values as the body holds them
                let column = |m: &[TokenStream], j: usize| {
                    let c = (0..nq).map(|i| &m[i * nq + j]);
                    quote! { [#(#c),*] }
                };
                let minv = (0..nq).map(|j| column(one.0, j));
                let products = |(r, zero): (&[TokenStream], &[bool])| {
                    let c = (0..nq).map(|j| {
                        if (0..nq).all(|i| zero[i * nq + j]) {
                            quote! { [0.0; NQ] }
                        } else {
                            let c = column(r, j);
                            quote! { dynamics_model::trig::Width::minus_column(width, &minv, &#c) }
                        }
                    });
                    quote! {
                        nalgebra::SMatrix::<f64, NQ, NQ>::from_data(nalgebra::ArrayStorage([#(#c),*]))
                    }
                };
                let (dq, dqd) = (products(two), products(three));
                return quote! {
                    let qdd = #qdd;
                    let minv = [#(#minv),*];
                    let dq = #dq;
                    let dqd = #dqd;
                    let dtau = nalgebra::SMatrix::<f64, NQ, NQ>::from_data(nalgebra::ArrayStorage(minv));
                    AbaDerivatives { qdd, dq, dqd, dtau }
                };
            }
            let dq = mat("dq", nq, nq, quote! { NQ }, quote! { NQ }, one.0, one.1);
            let dqd = mat("dqd", nq, nq, quote! { NQ }, quote! { NQ }, two.0, two.1);
            let dtau = mat("dtau", nq, nq, quote! { NQ }, quote! { NQ }, three.0, three.1);
            quote! { let qdd = #qdd; #dq #dqd #dtau AbaDerivatives { qdd, dq, dqd, dtau } }
        }),
    });
    } else {
        let m = model.clone();
        // (beyond, `support` composes the generated functions instead)
        if one_pass(model) {
            specs.push(FnSpec {
            name: "aba_derivatives".into(),
            doc: " Forward dynamics and its exact Jacobians ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (= M⁻¹) by Carpentier & Mansard's identities: differentiating RNEA(q, q̇, q̈(q, q̇, τ)) = τ gives ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at the solution q̈. Straight-line: M by CRBA, its leaves-first LᵀDL, q̈, M⁻¹ and the joint terms of ∂RNEA; then, vectorised for the CPU, ∂RNEA's pairwise dot products as two thin matrix products and −M⁻¹ ∂RNEA as one (kernels detected at run time).".into(),
            args: vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone())],
            ret: quote! { AbaDerivatives },
            build: Box::new(move || {
                let (q, qd, tau) = (inputs(&m, "q"), inputs(&m, "qd"), inputs(&m, "tau"));
                let fr = kinematics::frames(&m, &q);
                let t = aba_derivatives::terms(&m, &fr, &qd, &tau);
                let n = m.nq;
                let mut out = t.qdd;
                out.extend(t.minv.into_iter().flatten());
                // own (n × 12): row i = [y_i, b_i]; by (12 × 2n): column j = [p_j, −u_j] (∂/∂q_j),
                // column n + j = [−2 u_j, s_j] (∂/∂q̇_j): (own · by)_ij is ∂τ_i/∂q_j for j = i or
                // an ancestor of i (RNEA derivatives, rnea_derivatives.rs)
                let two = Expr::constant(2.0);
                let own: Vec<Vec<Expr>> =
                    t.joints.iter().map(|j| j.y.iter().chain(&j.b).copied().collect()).collect();
                let by: Vec<Vec<Expr>> = (0..12)
                    .map(|c| {
                        let q = t.joints.iter().map(|j| if c < 6 { j.p[c] } else { -j.u[c - 6] });
                        let qd = t.joints.iter().map(|j| if c < 6 { -(two * j.u[c]) } else { j.s[c - 6] });
                        q.chain(qd).collect()
                    })
                    .collect();
                // axes (n × 6): row j = s_j; responses (6 × 2n): column i = e_i, n + i = g_i:
                // (axes · responses)_ji is ∂τ_j/∂q_i for j a strict ancestor of i
                let axes: Vec<Vec<Expr>> = t.joints.iter().map(|j| j.s.to_vec()).collect();
                let responses: Vec<Vec<Expr>> = (0..6)
                    .map(|c| t.joints.iter().map(|j| j.e[c]).chain(t.joints.iter().map(|j| j.g[c])).collect())
                    .collect();
                for (rows, cols) in [(own, by), (axes, responses)] {
                    // a component zero on one side for every joint is zero on both: `finish`
                    // drops it, and nothing computes it
                    let k = cols.len();
                    let used: Vec<bool> = (0..k)
                        .map(|c| rows.iter().any(|r| !r[c].is_zero()) && cols[c].iter().any(|e| !e.is_zero()))
                        .collect();
                    let keep = |c: usize, e: Expr| if used[c] { e } else { Expr::constant(0.0) };
                    out.extend(rows.iter().flat_map(|r| r.iter().enumerate().map(|(c, e)| keep(c, *e))));
                    out.extend(cols.iter().enumerate().flat_map(|(c, col)| col.iter().map(move |e| keep(c, *e))));
                }
                debug_assert_eq!(out.len(), n + n * n + 12 * n + 24 * n + 6 * n + 12 * n);
                out
            }),
            finish: Box::new(move |outs, zero| {
                let (n, s) = (nq, nq * nq);
                let qdd = vector_ctor(quote! { NQ }, &outs[..n]);
                let minv = mat("minv", n, n, quote! { NQ }, quote! { NQ }, &outs[n..n + s], &zero[n..n + s]);
                let own = n + s;
                let by = own + 12 * n;
                let axes = by + 24 * n;
                let responses = axes + 6 * n;
                // keep the components that are nonzero on both sides of some product (a planar
                // model's motions have three of six)
                let thin = |rows_at: usize, cols_at: usize, k: usize, name: (&str, &str)| {
                    let mut kept: Vec<usize> = (0..k)
                        .filter(|&c| {
                            (0..n).any(|i| !zero[rows_at + i * k + c])
                                && (0..2 * n).any(|j| !zero[cols_at + c * 2 * n + j])
                        })
                        .collect();
                    if kept.is_empty() {
                        kept.push(0);
                    }
                    let kl = Literal::usize_unsuffixed(kept.len());
                    let pick = |at: usize, rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> usize| {
                        let mut o = Vec::new();
                        let mut z = Vec::new();
                        for r in 0..rows {
                            for c in 0..cols {
                                o.push(outs[at + f(r, c)].clone());
                                z.push(zero[at + f(r, c)]);
                            }
                        }
                        (o, z)
                    };
                    let (lo, lz) = pick(rows_at, n, kept.len(), &|r, c| r * k + kept[c]);
                    let (ro, rz) = pick(cols_at, kept.len(), 2 * n, &|r, c| kept[r] * 2 * n + c);
                    let mut t = mat(name.0, n, kept.len(), quote! { NQ }, quote! { #kl }, &lo, &lz);
                    t.extend(mat(name.1, kept.len(), 2 * n, quote! { #kl }, quote! { { 2 * NQ } }, &ro, &rz));
                    t
                };
                let pairs = thin(own, by, 12, ("pair_rows", "pair_columns"));
                let ancestors = thin(axes, responses, 6, ("axis_rows", "response_columns"));
                quote! {
                    let qdd = #qdd;
                    #minv
                    #pairs
                    #ancestors
                    const SIDES: dynamics_model::dense::PairSides<NQ> =
                        dynamics_model::dense::PairSides::of(&DOF_PARENTS);
                    let r = dynamics_model::dense::tree_pair_products(
                        &pair_rows,
                        &pair_columns,
                        &axis_rows,
                        &response_columns,
                        &SIDES,
                    );
                    let (dq, dqd) = dynamics_model::dense::minus_product_blocks(&minv, &r);
                    AbaDerivatives { qdd, dq, dqd, dtau: minv }
                }
            }),
        });
        }
    }
    if nc == 0 {
        return specs;
    }

    let m = model.clone();
    specs.push(FnSpec {
        name: "contact_drift_derivatives".into(),
        doc: " ∂(J̇_c q̇)/∂q and ∂(J̇_c q̇)/∂q̇ of all contact rows (NR × NQ each).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: quote! { (nalgebra::SMatrix<f64, NR, NQ>, nalgebra::SMatrix<f64, NR, NQ>) },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m, "q"), inputs(&m, "qd"));
            let fr = kinematics::frames(&m, &q);
            let d = contact::drift(&m, &fr, &qd);
            let vars: Vec<Expr> = q.iter().chain(&qd).copied().collect();
            blocks(&jacobian(&d, &vars), 2, m.nq)
        }),
        finish: Box::new(move |outs, zero| {
            let s = nr * nq;
            let dq = mat(
                "dq",
                nr,
                nq,
                quote! { NR },
                quote! { NQ },
                &outs[..s],
                &zero[..s],
            );
            let dqd = mat(
                "dqd",
                nr,
                nq,
                quote! { NR },
                quote! { NQ },
                &outs[s..2 * s],
                &zero[s..2 * s],
            );
            quote! { #dq #dqd (dq, dqd) }
        }),
    });

    let lambda = |m: &Model| -> Vec<Expr> {
        (0..m.contacts.len() * m.contact_dim())
            .map(|r| Expr::input(&format!("lambda[{r}]"), &format!("lambda_{r}")))
            .collect()
    };
    let partial_tail = move |outs: &[TokenStream],
                             zero: &[bool],
                             groups: &[&str],
                             ty: TokenStream|
          -> TokenStream {
        // outputs: for each group, F rows (nr) then G rows (nq), row-major over nq columns
        let mut lets = TokenStream::new();
        let mut fields = Vec::new();
        let mut k = 0;
        for g in groups {
            let (f, gname) = (format!("df_d{g}"), format!("dg_d{g}"));
            let (fs, gs) = (nr * nq, nq * nq);
            lets.extend(mat(
                &f,
                nr,
                nq,
                quote! { NR },
                quote! { NQ },
                &outs[k..k + fs],
                &zero[k..k + fs],
            ));
            k += fs;
            lets.extend(mat(
                &gname,
                nq,
                nq,
                quote! { NQ },
                quote! { NQ },
                &outs[k..k + gs],
                &zero[k..k + gs],
            ));
            k += gs;
            fields.push(format_ident!("{}", f));
            fields.push(format_ident!("{}", gname));
        }
        quote! { #lets #ty { #(#fields),* } }
    };
    if algorithm.forward_mode(nq) {
        specs.extend(forward_partials(model, lambda, partial_tail));
        return specs;
    }
    // −M⁻¹ ∂RNEA: the implicit partials at the solution's acceleration (velocity), so that only
    // RNEA and the contact kinematics are differentiated
    let m = model.clone();
    specs.push(FnSpec {
        name: "contact_acceleration_partials".into(),
        doc: " J, and at fixed q̈ and λ: ∂/∂(q, q̇) of RNEA(q, q̇, q̈) − Jᵀλ and of the contact rows' acceleration J q̈ + J̇q̇ (what `contact_partials` needs of the model).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("qdd", vq.clone()), ("lambda", quote! { &nalgebra::SVector<f64, NR> })],
        ret: quote! { AccelerationPartials },
        build: Box::new(move || {
            let (q, qd, qdd) = (inputs(&m, "q"), inputs(&m, "qd"), inputs(&m, "qdd"));
            let l = lambda(&m);
            let fr = kinematics::frames(&m, &q);
            let (jac, _) = contact::jacobian_rows(&m, &fr);
            let jt_l = contact::jacobian_transpose_times(&jac, &l, m.nq);
            // ∂RNEA analytically; the contact terms (kinematics only) by forward tangents
            let (rq, rqd) = rnea_derivatives::rnea_derivatives(&m, &fr, &qd, &qdd, true);
            let mut rows: Vec<Expr> = jt_l.iter().map(|f| -*f).collect();
            let drift = contact::drift(&m, &fr, &qd);
            rows.extend(jac.iter().zip(&drift).map(|(row, d)| contact::dot(row, &qdd) + *d));
            let vars: Vec<Expr> = q.iter().chain(&qd).copied().collect();
            let mut d = blocks(&jacobian(&rows, &vars), 2, m.nq);
            // d: per group, nq rows of −∂(Jᵀλ) then nr rows of ∂(J q̈ + J̇q̇); add ∂RNEA
            let per = (m.nq + nr) * m.nq;
            for (g, r) in [rq, rqd].iter().enumerate() {
                for (i, row) in r.iter().enumerate() {
                    for (jj, x) in row.iter().enumerate() {
                        let k = g * per + i * m.nq + jj;
                        d[k] = d[k] + *x;
                    }
                }
            }
            let mut out: Vec<Expr> = jac.iter().flatten().copied().collect();
            out.extend(d);
            out
        }),
        finish: Box::new(move |outs, zero| {
            let (j, t, a) = (nr * nq, nq * nq, nr * nq);
            let mut k = j;
            let mut lets = mat("j", nr, nq, quote! { NR }, quote! { NQ }, &outs[..j], &zero[..j]);
            for g in ["dq", "dqd"] {
                lets.extend(mat(&format!("dtau_{g}"), nq, nq, quote! { NQ }, quote! { NQ }, &outs[k..k + t], &zero[k..k + t]));
                k += t;
                lets.extend(mat(&format!("dacc_{g}"), nr, nq, quote! { NR }, quote! { NQ }, &outs[k..k + a], &zero[k..k + a]));
                k += a;
            }
            quote! { #lets AccelerationPartials { j, dtau_dq, dacc_dq, dtau_dqd, dacc_dqd } }
        }),
    });
    let m = model.clone();
    specs.push(FnSpec {
        name: "impulse_velocity_partials".into(),
        doc: " J, and at fixed Δq̇, q̇⁺ and Λ: ∂/∂q of M(q) Δq̇ − JᵀΛ (RNEA at zero velocity, no gravity) and of the contact rows' velocity J q̇⁺ (what `impulse_partials` needs of the model).".into(),
        args: vec![("q", vq.clone()), ("dv", vq.clone()), ("qd_plus", vq.clone()), ("lambda", quote! { &nalgebra::SVector<f64, NR> })],
        ret: quote! { VelocityPartials },
        build: Box::new(move || {
            let (q, dv, qd_plus) = (inputs(&m, "q"), inputs(&m, "dv"), inputs(&m, "qd_plus"));
            let l = lambda(&m);
            let fr = kinematics::frames(&m, &q);
            let (jac, _) = contact::jacobian_rows(&m, &fr);
            let jt_l = contact::jacobian_transpose_times(&jac, &l, m.nq);
            // ∂(M Δq̇)/∂q is ∂RNEA/∂q at q̇ = 0 without gravity, analytically
            let still = vec![Expr::constant(0.0); m.nq];
            let (rq, _) = rnea_derivatives::rnea_derivatives(&m, &fr, &still, &dv, false);
            let mut rows: Vec<Expr> = jt_l.iter().map(|f| -*f).collect();
            rows.extend(jac.iter().map(|row| contact::dot(row, &qd_plus)));
            let mut d = blocks(&jacobian(&rows, &q), 1, m.nq);
            for (i, row) in rq.iter().enumerate() {
                for (jj, x) in row.iter().enumerate() {
                    d[i * m.nq + jj] = d[i * m.nq + jj] + *x;
                }
            }
            let mut out: Vec<Expr> = jac.iter().flatten().copied().collect();
            out.extend(d);
            out
        }),
        finish: Box::new(move |outs, zero| {
            let (j, t) = (nr * nq, nq * nq);
            let lets = [
                mat("j", nr, nq, quote! { NR }, quote! { NQ }, &outs[..j], &zero[..j]),
                mat("dtau_dq", nq, nq, quote! { NQ }, quote! { NQ }, &outs[j..j + t], &zero[j..j + t]),
                mat("dvel_dq", nr, nq, quote! { NR }, quote! { NQ }, &outs[j + t..], &zero[j + t..]),
            ];
            quote! { #(#lets)* VelocityPartials { j, dtau_dq, dvel_dq } }
        }),
    });
    specs
}

/// `contact_partials` and `impulse_partials` by forward-mode tangents of one articulated-body
/// solve each (small models).
fn forward_partials(
    model: &Model,
    lambda: impl Fn(&Model) -> Vec<Expr> + Copy + 'static,
    partial_tail: impl Fn(&[TokenStream], &[bool], &[&str], TokenStream) -> TokenStream + Copy + 'static,
) -> Vec<FnSpec> {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let mut specs = Vec::new();
    let m = model.clone();
    specs.push(FnSpec {
        name: "contact_partials".into(),
        doc: " ∂F/∂(q, q̇, τ) and ∂G/∂(q, q̇, τ) at fixed λ for F = Ω λ + J q̈_f + J̇ q̇ and G = q̈_f + M⁻¹Jᵀ λ (the contact algorithm's implicit derivatives).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone()), ("lambda", quote! { &nalgebra::SVector<f64, NR> })],
        ret: quote! { ContactPartials },
        build: Box::new(move || {
            let (q, qd, tau) = (inputs(&m, "q"), inputs(&m, "qd"), inputs(&m, "tau"));
            let l = lambda(&m);
            let fr = kinematics::frames(&m, &q);
            let art = aba::articulated(&m, &fr).coupled(&m, &fr);
            // G = q̈_f + M⁻¹Jᵀλ is forward dynamics under τ + Jᵀλ, and F = Ωλ + J q̈_f + J̇q̇ is
            // the contact rows' acceleration J G + J̇q̇: one articulated-body solve, not one per row
            let (jac, _) = contact::jacobian_rows(&m, &fr);
            let jt_l = contact::jacobian_transpose_times(&jac, &l, m.nq);
            let tau_c: Vec<Expr> = tau.iter().zip(&jt_l).map(|(t, f)| *t + *f).collect();
            let g = aba::aba(&m, &fr, &art, &qd, &tau_c);
            let drift = contact::drift(&m, &fr, &qd);
            let mut out: Vec<Expr> = jac.iter().zip(&drift).map(|(row, d)| contact::dot(row, &g) + *d).collect();
            out.extend(g);
            let vars: Vec<Expr> = q.iter().chain(&qd).chain(&tau).copied().collect();
            let jac = jacobian(&out, &vars);
            blocks(&jac, 3, m.nq)
        }),
        finish: Box::new(move |outs, zero| partial_tail(outs, zero, &["q", "qd", "tau"], quote! { ContactPartials })),
    });
    let m = model.clone();
    specs.push(FnSpec {
        name: "impulse_partials".into(),
        doc: " ∂F/∂(q, q̇⁻) and ∂G/∂(q, q̇⁻) at fixed Λ for F = Ω Λ + J q̇⁻ and G = q̇⁻ + M⁻¹Jᵀ Λ (the impulse map's implicit derivatives).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("lambda", quote! { &nalgebra::SVector<f64, NR> })],
        ret: quote! { ImpulsePartials },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m, "q"), inputs(&m, "qd"));
            let l = lambda(&m);
            let fr = kinematics::frames(&m, &q);
            let art = aba::articulated(&m, &fr).coupled(&m, &fr);
            // G = q̇⁻ + M⁻¹JᵀΛ (one M⁻¹ application), and F = ΩΛ + J q̇⁻ = J G
            let (jac, _) = contact::jacobian_rows(&m, &fr);
            let jt_l = contact::jacobian_transpose_times(&jac, &l, m.nq);
            let dv = aba::minv_times(&m, &fr, &art, &jt_l, "M⁻¹ J_cᵀ Λ: ABA passes 2–3 on the impulses' torques");
            let g: Vec<Expr> = qd.iter().zip(&dv).map(|(v, d)| *v + *d).collect();
            let mut out: Vec<Expr> = jac.iter().map(|row| contact::dot(row, &g)).collect();
            out.extend(g);
            let vars: Vec<Expr> = q.iter().chain(&qd).copied().collect();
            let jac = jacobian(&out, &vars);
            blocks(&jac, 2, m.nq)
        }),
        finish: Box::new(move |outs, zero| partial_tail(outs, zero, &["q", "qd"], quote! { ImpulsePartials })),
    });
    specs
}

/// Types and numeric tails of the derivative functions (need contacts); with
/// [`DerivativeAlgorithm::RneaMinv`], `contact_partials` and `impulse_partials` themselves.
pub(crate) fn contact_support(forward_mode: bool) -> TokenStream {
    let analytical = (!forward_mode).then(|| {
        quote! {
            /// Output of [`contact_acceleration_partials`].
            #[derive(Clone, Debug)]
            pub struct AccelerationPartials {
                pub j: nalgebra::SMatrix<f64, NR, NQ>,
                pub dtau_dq: nalgebra::SMatrix<f64, NQ, NQ>,
                pub dacc_dq: nalgebra::SMatrix<f64, NR, NQ>,
                pub dtau_dqd: nalgebra::SMatrix<f64, NQ, NQ>,
                pub dacc_dqd: nalgebra::SMatrix<f64, NR, NQ>,
            }

            /// Output of [`impulse_velocity_partials`].
            #[derive(Clone, Debug)]
            pub struct VelocityPartials {
                pub j: nalgebra::SMatrix<f64, NR, NQ>,
                pub dtau_dq: nalgebra::SMatrix<f64, NQ, NQ>,
                pub dvel_dq: nalgebra::SMatrix<f64, NR, NQ>,
            }

            /// ∂F/∂(q, q̇, τ) and ∂G/∂(q, q̇, τ) at fixed λ for F = Ω λ + J q̈_f + J̇ q̇ and
            /// G = q̈_f + M⁻¹Jᵀ λ. G solves RNEA(q, q̇, G) − Jᵀλ = τ, so ∂G/∂x = −M⁻¹ ∂(RNEA − Jᵀλ)/∂x
            /// at G, ∂G/∂τ = M⁻¹; F = J G + J̇q̇, so ∂F/∂x = J ∂G/∂x + ∂(J q̈ + J̇q̇)/∂x at q̈ = G.
            pub fn contact_partials(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                tau: &nalgebra::SVector<f64, NQ>,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ContactPartials {
                contact_partials_with(q, qd, tau, &contact_terms(q, qd, tau), lambda)
            }

            /// [`contact_partials`] from the [`contact_terms`] at (q, q̇, τ), which the caller
            /// has already computed.
            fn contact_partials_with(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                _tau: &nalgebra::SVector<f64, NQ>,
                t: &ContactTerms,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ContactPartials {
                let g = t.qdd_free + t.minv_jt * lambda;
                let p = contact_acceleration_partials(q, qd, &g, lambda);
                let minv = mass_matrix_inverse(q);
                let dg_dq = dynamics_model::dense::scaled_product(-1.0, &minv, &p.dtau_dq);
                let dg_dqd = dynamics_model::dense::scaled_product(-1.0, &minv, &p.dtau_dqd);
                ContactPartials {
                    df_dq: p.j * dg_dq + p.dacc_dq,
                    dg_dq,
                    df_dqd: p.j * dg_dqd + p.dacc_dqd,
                    dg_dqd,
                    df_dtau: p.j * minv,
                    dg_dtau: minv,
                }
            }

            /// ∂F/∂(q, q̇⁻) and ∂G/∂(q, q̇⁻) at fixed Λ for F = Ω Λ + J q̇⁻ and G = q̇⁻ + M⁻¹JᵀΛ.
            /// M(q)(G − q̇⁻) = JᵀΛ gives ∂G/∂q = −M⁻¹ ∂(M Δq̇ − JᵀΛ)/∂q at Δq̇ = G − q̇⁻, ∂G/∂q̇⁻ = I;
            /// F = J G.
            pub fn impulse_partials(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ImpulsePartials {
                impulse_partials_with(q, qd, &impulse_terms(q, qd), lambda)
            }

            /// [`impulse_partials`] from the [`impulse_terms`] at (q, q̇⁻), which the caller
            /// has already computed.
            fn impulse_partials_with(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                t: &ImpulseTerms,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ImpulsePartials {
                let dv = t.minv_jt * lambda;
                let p = impulse_velocity_partials(q, &dv, &(qd + dv), lambda);
                let dg_dq = -(mass_matrix_inverse(q) * p.dtau_dq);
                ImpulsePartials {
                    df_dq: p.j * dg_dq + p.dvel_dq,
                    dg_dq,
                    df_dqd: p.j,
                    dg_dqd: nalgebra::SMatrix::identity(),
                }
            }
        }
    });
    // forward mode's partials are generated whole; the terms the caller has are not needed
    let forward = forward_mode.then(|| {
        quote! {
            fn contact_partials_with(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                tau: &nalgebra::SVector<f64, NQ>,
                _t: &ContactTerms,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ContactPartials {
                contact_partials(q, qd, tau, lambda)
            }

            fn impulse_partials_with(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                _t: &ImpulseTerms,
                lambda: &nalgebra::SVector<f64, NR>,
            ) -> ImpulsePartials {
                impulse_partials(q, qd, lambda)
            }
        }
    });
    quote! {
        #analytical
        #forward
        /// Output of [`contact_partials`] (F rows: NR, G rows: NQ).
        #[derive(Clone, Debug)]
        pub struct ContactPartials {
            pub df_dq: nalgebra::SMatrix<f64, NR, NQ>,
            pub dg_dq: nalgebra::SMatrix<f64, NQ, NQ>,
            pub df_dqd: nalgebra::SMatrix<f64, NR, NQ>,
            pub dg_dqd: nalgebra::SMatrix<f64, NQ, NQ>,
            pub df_dtau: nalgebra::SMatrix<f64, NR, NQ>,
            pub dg_dtau: nalgebra::SMatrix<f64, NQ, NQ>,
        }

        /// Output of [`impulse_partials`].
        #[derive(Clone, Debug)]
        pub struct ImpulsePartials {
            pub df_dq: nalgebra::SMatrix<f64, NR, NQ>,
            pub dg_dq: nalgebra::SMatrix<f64, NQ, NQ>,
            pub df_dqd: nalgebra::SMatrix<f64, NR, NQ>,
            pub dg_dqd: nalgebra::SMatrix<f64, NQ, NQ>,
        }

        /// The contact algorithm with its exact first derivatives. Forces are stacked per contact
        /// row (zero rows for inactive contacts).
        #[derive(Clone, Debug)]
        pub struct ConstrainedDerivatives {
            pub qdd: nalgebra::SVector<f64, NQ>,
            pub forces: nalgebra::SVector<f64, NR>,
            pub dqdd_dq: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dqdd_dqd: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dqdd_dtau: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dforces_dq: nalgebra::SMatrix<f64, NR, NQ>,
            pub dforces_dqd: nalgebra::SMatrix<f64, NR, NQ>,
            pub dforces_dtau: nalgebra::SMatrix<f64, NR, NQ>,
        }

        /// The impulse map with its exact first derivatives (impulses stacked per contact row).
        #[derive(Clone, Debug)]
        pub struct ImpulseDerivatives {
            pub qd_plus: nalgebra::SVector<f64, NQ>,
            pub impulses: nalgebra::SVector<f64, NR>,
            pub dqd_plus_dq: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dqd_plus_dqd: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dimpulses_dq: nalgebra::SMatrix<f64, NR, NQ>,
            pub dimpulses_dqd: nalgebra::SMatrix<f64, NR, NQ>,
        }

        /// [`constrained_dynamics`] and its derivatives ∂/∂q, ∂/∂q̇, ∂/∂τ; `None` if degenerate.
        pub fn constrained_dynamics_derivatives(
            q: &nalgebra::SVector<f64, NQ>,
            qd: &nalgebra::SVector<f64, NQ>,
            tau: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<ConstrainedDerivatives> {
            let t = contact_terms(q, qd, tau);
            let chol = masked_cholesky(&t.omega, active)?;
            let lambda = -chol.solve(&mask_rows(t.rhs, active));
            let p = contact_partials_with(q, qd, tau, &t, &lambda);
            let dl_dq = -chol.solve(&mask_rows(p.df_dq, active));
            let dl_dqd = -chol.solve(&mask_rows(p.df_dqd, active));
            let dl_dtau = -chol.solve(&mask_rows(p.df_dtau, active));
            Some(ConstrainedDerivatives {
                qdd: t.qdd_free + t.minv_jt * lambda,
                forces: lambda,
                dqdd_dq: p.dg_dq + t.minv_jt * dl_dq,
                dqdd_dqd: p.dg_dqd + t.minv_jt * dl_dqd,
                dqdd_dtau: p.dg_dtau + t.minv_jt * dl_dtau,
                dforces_dq: dl_dq,
                dforces_dqd: dl_dqd,
                dforces_dtau: dl_dtau,
            })
        }

        /// [`impulse`] and its derivatives ∂/∂q, ∂/∂q̇⁻; `None` if degenerate.
        pub fn impulse_derivatives(
            q: &nalgebra::SVector<f64, NQ>,
            qd_minus: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<ImpulseDerivatives> {
            let t = impulse_terms(q, qd_minus);
            let chol = masked_cholesky(&t.omega, active)?;
            let lambda = -chol.solve(&mask_rows(t.rhs, active));
            let p = impulse_partials_with(q, qd_minus, &t, &lambda);
            let dl_dq = -chol.solve(&mask_rows(p.df_dq, active));
            let dl_dqd = -chol.solve(&mask_rows(p.df_dqd, active));
            Some(ImpulseDerivatives {
                qd_plus: qd_minus + t.minv_jt * lambda,
                impulses: lambda,
                dqd_plus_dq: p.dg_dq + t.minv_jt * dl_dq,
                dqd_plus_dqd: p.dg_dqd + t.minv_jt * dl_dqd,
                dimpulses_dq: dl_dq,
                dimpulses_dqd: dl_dqd,
            })
        }
    }
}

/// Whether a large (not forward-mode) model's `aba_derivatives` is generated as one pass.
pub(crate) fn one_pass(model: &Model) -> bool {
    aba_derivatives::unrolled_inverse_cost(model) <= aba_derivatives::UNROLLED_INVERSE_UP_TO
}

/// Types of the derivative functions that exist for every model, and the large models'
/// (not forward-mode) M⁻¹, and their `aba_derivatives` where it is composed (`one_pass`).
pub(crate) fn support(forward_mode: bool, one_pass: bool) -> TokenStream {
    let composed = (!forward_mode && !one_pass).then(|| {
        quote! {
            /// Forward dynamics and its exact Jacobians ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ (= M⁻¹) by
            /// Carpentier & Mansard's identities, ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at the
            /// solution q̈: the generated ABA, M and ∂RNEA, M⁻¹ by a vectorised Cholesky, and one
            /// product by the CPU's own vector kernels (detected at run time) for both blocks.
            pub fn aba_derivatives(
                q: &nalgebra::SVector<f64, NQ>,
                qd: &nalgebra::SVector<f64, NQ>,
                tau: &nalgebra::SVector<f64, NQ>,
            ) -> AbaDerivatives {
                let qdd = aba(q, qd, tau);
                let (dtau_dq, dtau_dqd) = rnea_derivatives(q, qd, &qdd);
                let dtau = mass_matrix_inverse(q);
                let mut r = nalgebra::SMatrix::<f64, NQ, { 2 * NQ }>::zeros();
                r.fixed_columns_mut::<NQ>(0).copy_from(&dtau_dq);
                r.fixed_columns_mut::<NQ>(NQ).copy_from(&dtau_dqd);
                let (dq, dqd) = dynamics_model::dense::minus_product_blocks(&dtau, &r);
                AbaDerivatives { qdd, dq, dqd, dtau }
            }
        }
    });
    let inverse = (!forward_mode).then(|| {
        quote! {
            /// M(q)⁻¹ by a vectorised Cholesky of the generated M
            /// ([`dynamics_model::cholesky`]). M is positive definite for every model the
            /// generator accepts; the entries would be NaN if rounding ever made it not so.
            pub fn mass_matrix_inverse(q: &nalgebra::SVector<f64, NQ>) -> nalgebra::SMatrix<f64, NQ, NQ> {
                dynamics_model::cholesky::spd_inverse(&mass_matrix(q))
                    .unwrap_or_else(|| nalgebra::SMatrix::repeat(f64::NAN))
            }


        }
    });
    quote! {
        #composed
        #inverse
        /// Output of [`aba_derivatives`].
        #[derive(Clone, Debug)]
        pub struct AbaDerivatives {
            pub qdd: nalgebra::SVector<f64, NQ>,
            pub dq: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dqd: nalgebra::SMatrix<f64, NQ, NQ>,
            pub dtau: nalgebra::SMatrix<f64, NQ, NQ>,
        }
    }
}
