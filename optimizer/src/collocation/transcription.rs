//! The NLP of a transcribed [`Ocp`]: variables, constraint rows and the sparse Jacobian and
//! Hessian patterns, declared once from the schemes' coefficient tables.
//!
//! Variables, per phase: (x_p, u_p) at every collocation point p (nodes, and midpoints for
//! Hermite–Simpson), in time order — so the Jacobian is banded — then the duration T if free.
//! Rows, per phase: per segment the scheme's defects (nx each) and, with DIRCOL's linear
//! controls, u_m − ½(u_k + u_{k+1}); then the path constraints at every point; last the
//! boundary/linkage rows. The Hessian of the Lagrangian is assembled per point from central
//! differences of the exact Jacobians (the dynamics' second derivatives are not asked for),
//! plus the duration couplings, which follow exactly from h = T Δτ.

use super::interpolation::{PhaseTrajectory, Trajectory};
use super::ocp::{Endpoints, Ocp};
use super::phase::{Phase, PointEval, Scheme};
use super::SchemeTable;
use crate::nlp::{EvalError, EvalResult, Nlp};
use rayon::prelude::*;
use std::cell::RefCell;
use std::rc::Rc;

pub(crate) struct PhaseLayout {
    pub nx: usize,
    pub nu: usize,
    pub ng: usize,
    pub table: SchemeTable,
    pub segments: usize,
    pub points: usize,
    pub var: usize,
    pub t_var: Option<usize>,
    pub row: usize,
    pub rows_per_segment: usize,
    pub path_row: usize,
    pub linear_controls: bool,
    /// Normalised time of every point.
    pub tau: Vec<f64>,
    pub mesh: Vec<f64>,
}

impl PhaseLayout {
    fn point_var(&self, p: usize) -> usize {
        self.var + p * (self.nx + self.nu)
    }
    fn first_point(&self, k: usize) -> usize {
        k * self.table.stride
    }
}

/// Dynamics, path and cost data at every point of every phase, for one x.
struct PointData {
    x: Vec<f64>,
    derivatives: bool,
    /// [phase][point]
    f: Vec<Vec<Vec<f64>>>,
    fx: Vec<Vec<Vec<f64>>>,
    fu: Vec<Vec<Vec<f64>>>,
    /// ∂f/∂t (only for free durations).
    ft: Vec<Vec<Vec<f64>>>,
    g: Vec<Vec<Vec<f64>>>,
    gx: Vec<Vec<Vec<f64>>>,
    gu: Vec<Vec<Vec<f64>>>,
    l: Vec<Vec<f64>>,
    lx: Vec<Vec<Vec<f64>>>,
    lu: Vec<Vec<Vec<f64>>>,
}

pub struct Transcription<'o, 'a> {
    pub ocp: &'o Ocp<'a>,
    pub(crate) layouts: Vec<PhaseLayout>,
    n: usize,
    m: usize,
    boundary_row: usize,
    /// Variable index of every endpoint entry (None: a fixed duration).
    endpoint_vars: Vec<Option<usize>>,
    endpoint_offsets: Vec<usize>,
    jac_structure: Vec<(usize, usize)>,
    hess_structure: Vec<(usize, usize)>,
    cache: RefCell<Option<Rc<PointData>>>,
}

impl<'o, 'a> Transcription<'o, 'a> {
    pub fn new(ocp: &'o Ocp<'a>) -> Result<Self, EvalError> {
        ocp.validate()?;
        let mut layouts = Vec::new();
        let (mut var, mut row) = (0, 0);
        for spec in &ocp.phases {
            let (nx, nu) = (spec.phase.num_states(), spec.phase.num_controls());
            let ng = spec.phase.num_path_constraints();
            let table = spec.scheme.table();
            let segments = spec.mesh.len() - 1;
            let points = segments * table.stride + 1;
            let linear_controls = spec.linear_midpoint_controls && table.stride == 2;
            let rows_per_segment = table.defects.len() * nx + if linear_controls { nu } else { 0 };
            let mut tau = Vec::with_capacity(points);
            for k in 0..segments {
                for &lt in &table.local_times {
                    tau.push(spec.mesh[k] + lt * (spec.mesh[k + 1] - spec.mesh[k]));
                }
            }
            tau.push(1.0);
            let t_var = spec.duration.is_free().then_some(var + points * (nx + nu));
            let layout = PhaseLayout {
                nx,
                nu,
                ng,
                table,
                segments,
                points,
                var,
                t_var,
                row,
                rows_per_segment,
                path_row: row + segments * rows_per_segment,
                linear_controls,
                tau,
                mesh: spec.mesh.clone(),
            };
            var += points * (nx + nu) + usize::from(t_var.is_some());
            row = layout.path_row + points * ng;
            layouts.push(layout);
        }
        let boundary_row = row;
        let m = row
            + ocp
                .boundaries
                .iter()
                .map(|b| b.num_constraints())
                .sum::<usize>();
        let mut endpoint_vars = Vec::new();
        let mut endpoint_offsets = Vec::new();
        for l in &layouts {
            endpoint_offsets.push(endpoint_vars.len());
            let (first, last) = (l.point_var(0), l.point_var(l.points - 1));
            endpoint_vars.extend((0..l.nx + l.nu).map(|j| Some(first + j)));
            endpoint_vars.extend((0..l.nx + l.nu).map(|j| Some(last + j)));
            endpoint_vars.push(l.t_var);
        }
        let mut t = Self {
            ocp,
            layouts,
            n: var,
            m,
            boundary_row,
            endpoint_vars,
            endpoint_offsets,
            jac_structure: Vec::new(),
            hess_structure: Vec::new(),
            cache: RefCell::new(None),
        };
        let mut js = Vec::new();
        t.visit_jacobian(None, &[], &mut |r, c, _| js.push((r, c)));
        t.jac_structure = js;
        t.hess_structure = t.hessian_pattern();
        Ok(t)
    }

    pub fn num_variables(&self) -> usize {
        self.n
    }

    fn duration(&self, i: usize, x: &[f64]) -> f64 {
        match self.layouts[i].t_var {
            Some(v) => x[v],
            None => self.ocp.phases[i].duration.guess(),
        }
    }

    fn endpoints(&self, x: &[f64]) -> Endpoints {
        let mut data = Vec::with_capacity(self.endpoint_vars.len());
        let mut dims = Vec::new();
        for (i, l) in self.layouts.iter().enumerate() {
            let (first, last) = (l.point_var(0), l.point_var(l.points - 1));
            data.extend_from_slice(&x[first..first + l.nx + l.nu]);
            data.extend_from_slice(&x[last..last + l.nx + l.nu]);
            data.push(self.duration(i, x));
            dims.push((l.nx, l.nu));
        }
        Endpoints {
            data,
            offsets: self.endpoint_offsets.clone(),
            dims,
        }
    }

    fn points(&self, x: &[f64], derivatives: bool) -> Result<Rc<PointData>, EvalError> {
        if let Some(c) = self.cache.borrow().as_ref() {
            if c.x == x && (c.derivatives || !derivatives) {
                return Ok(c.clone());
            }
        }
        let np = self.layouts.len();
        let mut d = PointData {
            x: x.to_vec(),
            derivatives,
            f: vec![vec![]; np],
            fx: vec![vec![]; np],
            fu: vec![vec![]; np],
            ft: vec![vec![]; np],
            g: vec![vec![]; np],
            gx: vec![vec![]; np],
            gu: vec![vec![]; np],
            l: vec![vec![]; np],
            lx: vec![vec![]; np],
            lu: vec![vec![]; np],
        };
        for (i, l) in self.layouts.iter().enumerate() {
            let phase = self.ocp.phases[i].phase;
            let t_total = self.duration(i, x);
            let (nx, nu, ng) = (l.nx, l.nu, l.ng);
            // Points are independent: in parallel on long phases.
            let point = |p: usize| -> Result<(PointEval, f64, [Vec<f64>; 3]), EvalError> {
                let mut e = PointEval::new(nx, nu, ng);
                let v = l.point_var(p);
                let (xs, us) = (&x[v..v + nx], &x[v + nx..v + nx + nu]);
                let t = t_total * l.tau[p];
                phase.evaluate(t, xs, us, derivatives, &mut e)?;
                check(&e.f, "dynamics", i, p)?;
                check(&e.g, "path constraints", i, p)?;
                let lv = phase.lagrange(xs, us);
                check(&[lv], "running cost", i, p)?;
                let (mut lx, mut lu, mut ft) = (vec![0.0; nx], vec![0.0; nu], vec![0.0; nx]);
                if derivatives {
                    check(&e.fx, "dynamics Jacobian", i, p)?;
                    check(&e.fu, "dynamics Jacobian", i, p)?;
                    phase.lagrange_gradient(xs, us, &mut lx, &mut lu);
                    if l.t_var.is_some() {
                        // Explicit time dependence, by a central difference in t.
                        let h = 1e-6 * t.abs().max(1.0);
                        let (mut fp, mut fm) = (vec![0.0; nx], vec![0.0; nx]);
                        phase.dynamics(t + h, xs, us, &mut fp)?;
                        phase.dynamics(t - h, xs, us, &mut fm)?;
                        for r in 0..nx {
                            ft[r] = (fp[r] - fm[r]) / (2.0 * h);
                        }
                    }
                }
                Ok((e, lv, [lx, lu, ft]))
            };
            let evaluated = map_points(l.points, point);
            for r in evaluated {
                let (e, lv, [lx, lu, ft]) = r?;
                d.f[i].push(e.f);
                d.g[i].push(e.g);
                d.l[i].push(lv);
                if derivatives {
                    d.fx[i].push(e.fx);
                    d.fu[i].push(e.fu);
                    d.gx[i].push(e.gx);
                    d.gu[i].push(e.gu);
                    d.lx[i].push(lx);
                    d.lu[i].push(lu);
                    d.ft[i].push(ft);
                }
            }
        }
        let d = Rc::new(d);
        *self.cache.borrow_mut() = Some(d.clone());
        Ok(d)
    }

    /// Emits every Jacobian entry (row, column, value) in a fixed order; with `data` None only
    /// the pattern (values 0).
    fn visit_jacobian(
        &self,
        data: Option<&PointData>,
        x: &[f64],
        emit: &mut dyn FnMut(usize, usize, f64),
    ) {
        for (i, l) in self.layouts.iter().enumerate() {
            let (nx, nu) = (l.nx, l.nu);
            let t_total = data.map_or(1.0, |_| self.duration(i, x));
            for k in 0..l.segments {
                let dtau = l.mesh[k + 1] - l.mesh[k];
                let h = t_total * dtau;
                let p0 = l.first_point(k);
                for (di, def) in l.table.defects.iter().enumerate() {
                    for r in 0..nx {
                        let row = l.row + k * l.rows_per_segment + di * nx + r;
                        for lp in 0..=l.table.stride {
                            let p = p0 + lp;
                            let a = coef(&def.states, lp);
                            let b = coef(&def.rates, lp);
                            let v = l.point_var(p);
                            if b != 0.0 {
                                for c in 0..nx {
                                    let val = data.map_or(0.0, |d| {
                                        (if c == r { a } else { 0.0 })
                                            + h * b * d.fx[i][p][r * nx + c]
                                    });
                                    emit(row, v + c, val);
                                }
                                for c in 0..nu {
                                    emit(
                                        row,
                                        v + nx + c,
                                        data.map_or(0.0, |d| h * b * d.fu[i][p][r * nu + c]),
                                    );
                                }
                            } else if a != 0.0 {
                                emit(row, v + r, a);
                            }
                        }
                        if let Some(tv) = l.t_var {
                            let val = data.map_or(0.0, |d| {
                                let mut s = 0.0;
                                for &(lp, b) in &def.rates {
                                    let p = p0 + lp;
                                    s += b * (dtau * d.f[i][p][r] + h * d.ft[i][p][r] * l.tau[p]);
                                }
                                s
                            });
                            emit(row, tv, val);
                        }
                    }
                }
                if l.linear_controls {
                    let base = l.row + k * l.rows_per_segment + l.table.defects.len() * nx;
                    for c in 0..nu {
                        emit(base + c, l.point_var(p0 + 1) + nx + c, 1.0);
                        emit(base + c, l.point_var(p0) + nx + c, -0.5);
                        emit(base + c, l.point_var(p0 + 2) + nx + c, -0.5);
                    }
                }
            }
            for p in 0..l.points {
                let v = l.point_var(p);
                for r in 0..l.ng {
                    let row = l.path_row + p * l.ng + r;
                    for c in 0..nx {
                        emit(row, v + c, data.map_or(0.0, |d| d.gx[i][p][r * nx + c]));
                    }
                    for c in 0..nu {
                        emit(
                            row,
                            v + nx + c,
                            data.map_or(0.0, |d| d.gu[i][p][r * nu + c]),
                        );
                    }
                }
            }
        }
        // Boundary rows: dense over the endpoint variables (their Jacobians come separately).
        let mut row = self.boundary_row;
        let jacs = data.map(|_| self.boundary_jacobians(x));
        for (bi, b) in self.ocp.boundaries.iter().enumerate() {
            let len = self.endpoint_vars.len();
            for r in 0..b.num_constraints() {
                for (j, var) in self.endpoint_vars.iter().enumerate() {
                    if let Some(v) = var {
                        let val = jacs.as_ref().map_or(0.0, |js| js[bi][r * len + j]);
                        emit(row, *v, val);
                    }
                }
                row += 1;
            }
        }
    }

    fn boundary_jacobians(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let e = self.endpoints(x);
        self.ocp
            .boundaries
            .iter()
            .map(|b| {
                let mut j = vec![0.0; b.num_constraints() * e.data.len()];
                let _ = b.jacobian(&e, &mut j);
                j
            })
            .collect()
    }

    fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for l in &self.layouts {
            let w = l.nx + l.nu;
            for p in 0..l.points {
                let v = l.point_var(p);
                for a in 0..w {
                    for b in 0..=a {
                        s.push((v + a, v + b));
                    }
                }
            }
            if let Some(tv) = l.t_var {
                for j in l.var..tv {
                    s.push((tv, j));
                }
                s.push((tv, tv));
            }
        }
        if !self.ocp.boundaries.is_empty() || self.ocp.mayer.is_some() {
            let vars: Vec<usize> = self.endpoint_vars.iter().flatten().copied().collect();
            for (a, &va) in vars.iter().enumerate() {
                for &vb in &vars[..=a] {
                    s.push((va.max(vb), va.min(vb)));
                }
            }
        }
        s
    }

    /// The collocated solution as continuous trajectories, one per phase.
    pub fn trajectory(&self, x: &[f64]) -> Result<Trajectory, EvalError> {
        let d = self.points(x, false)?;
        let mut phases = Vec::new();
        for (i, l) in self.layouts.iter().enumerate() {
            let t_total = self.duration(i, x);
            let mut states = Vec::new();
            let mut controls = Vec::new();
            for p in 0..l.points {
                let v = l.point_var(p);
                states.push(x[v..v + l.nx].to_vec());
                controls.push(x[v + l.nx..v + l.nx + l.nu].to_vec());
            }
            phases.push(PhaseTrajectory {
                scheme: self.ocp.phases[i].scheme,
                duration: t_total,
                times: l.tau.iter().map(|t| t * t_total).collect(),
                mesh: l.mesh.iter().map(|t| t * t_total).collect(),
                states,
                controls,
                rates: d.f[i].clone(),
            });
        }
        Ok(Trajectory { phases })
    }

    /// Index of (x_p, u_p) of a phase's point in the NLP vector, and of its duration if free.
    pub fn point_variable(&self, phase: usize, point: usize) -> usize {
        self.layouts[phase].point_var(point)
    }
    pub fn duration_variable(&self, phase: usize) -> Option<usize> {
        self.layouts[phase].t_var
    }
    pub fn num_points(&self, phase: usize) -> usize {
        self.layouts[phase].points
    }
    /// First row of a phase's path constraints at a point.
    pub fn path_row(&self, phase: usize, point: usize) -> usize {
        let l = &self.layouts[phase];
        l.path_row + point * l.ng
    }
    pub fn boundary_row(&self, boundary: usize) -> usize {
        self.boundary_row
            + self.ocp.boundaries[..boundary]
                .iter()
                .map(|b| b.num_constraints())
                .sum::<usize>()
    }
    /// Normalised times of a phase's points.
    pub fn point_times(&self, phase: usize) -> &[f64] {
        &self.layouts[phase].tau
    }
}

fn coef(list: &[(usize, f64)], lp: usize) -> f64 {
    list.iter().filter(|e| e.0 == lp).map(|e| e.1).sum()
}

fn check(v: &[f64], what: &str, phase: usize, point: usize) -> EvalResult {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(EvalError(format!(
            "{what}[{k}] = {} at phase {phase}, point {point}",
            v[k]
        ))),
    }
}

impl Nlp for Transcription<'_, '_> {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for (i, l) in self.layouts.iter().enumerate() {
            let spec = &self.ocp.phases[i];
            for p in 0..l.points {
                let v = l.point_var(p);
                lower[v..v + l.nx].copy_from_slice(&spec.state_bounds.0);
                upper[v..v + l.nx].copy_from_slice(&spec.state_bounds.1);
                lower[v + l.nx..v + l.nx + l.nu].copy_from_slice(&spec.control_bounds.0);
                upper[v + l.nx..v + l.nx + l.nu].copy_from_slice(&spec.control_bounds.1);
            }
            if let (
                Some(tv),
                super::Duration::Free {
                    lower: lo,
                    upper: hi,
                    ..
                },
            ) = (l.t_var, spec.duration)
            {
                lower[tv] = lo;
                upper[tv] = hi;
            }
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[..self.boundary_row].iter_mut().for_each(|v| *v = 0.0);
        upper[..self.boundary_row].iter_mut().for_each(|v| *v = 0.0);
        for (i, l) in self.layouts.iter().enumerate() {
            let (mut lo, mut hi) = (vec![0.0; l.ng], vec![0.0; l.ng]);
            self.ocp.phases[i].phase.path_bounds(&mut lo, &mut hi);
            let spec = &self.ocp.phases[i];
            for p in 0..l.points {
                let r = l.path_row + p * l.ng;
                lower[r..r + l.ng].copy_from_slice(&lo);
                upper[r..r + l.ng].copy_from_slice(&hi);
                if let Some(f) = &spec.path_lower_bound {
                    f(l.tau[p], &mut lower[r..r + l.ng]);
                }
                if p == 0 || p + 1 == l.points {
                    // Left to the boundary conditions: a row that repeats one of them would
                    // make the constraint gradients dependent and the multipliers unbounded.
                    for &k in &spec.interior_only_rows {
                        (lower[r + k], upper[r + k]) = (f64::NEG_INFINITY, f64::INFINITY);
                    }
                }
            }
        }
        let mut r = self.boundary_row;
        for b in &self.ocp.boundaries {
            let k = b.num_constraints();
            b.bounds(&mut lower[r..r + k], &mut upper[r..r + k]);
            r += k;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        for (i, l) in self.layouts.iter().enumerate() {
            let spec = &self.ocp.phases[i];
            for p in 0..l.points {
                let (xs, us) = spec.guess.at(l.tau[p]);
                let v = l.point_var(p);
                x[v..v + l.nx].copy_from_slice(&xs);
                x[v + l.nx..v + l.nx + l.nu].copy_from_slice(&us);
            }
            if spec.linear_midpoint_controls && spec.scheme == Scheme::HermiteSimpson {
                // Start on the constraint u_m = ½(u_k + u_{k+1}): a guess sampled from another
                // mesh is not on it wherever that mesh's nodes fall inside these segments.
                for k in 0..l.segments {
                    let p = l.first_point(k);
                    let (a, m, b) = (l.point_var(p), l.point_var(p + 1), l.point_var(p + 2));
                    for j in l.nx..l.nx + l.nu {
                        x[m + j] = 0.5 * (x[a + j] + x[b + j]);
                    }
                }
            }
            if let Some(tv) = l.t_var {
                x[tv] = spec.duration.guess();
            }
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        let d = self.points(x, false)?;
        let mut f = 0.0;
        for (i, l) in self.layouts.iter().enumerate() {
            let t_total = self.duration(i, x);
            for k in 0..l.segments {
                let h = t_total * (l.mesh[k + 1] - l.mesh[k]);
                for &(lp, w) in &l.table.quadrature {
                    f += h * w * d.l[i][l.first_point(k) + lp];
                }
            }
        }
        if let Some(m) = self.ocp.mayer {
            f += m(&self.endpoints(x));
        }
        Ok(f)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        let d = self.points(x, true)?;
        g.iter_mut().for_each(|v| *v = 0.0);
        for (i, l) in self.layouts.iter().enumerate() {
            let t_total = self.duration(i, x);
            for k in 0..l.segments {
                let dtau = l.mesh[k + 1] - l.mesh[k];
                let h = t_total * dtau;
                for &(lp, w) in &l.table.quadrature {
                    let p = l.first_point(k) + lp;
                    let v = l.point_var(p);
                    for c in 0..l.nx {
                        g[v + c] += h * w * d.lx[i][p][c];
                    }
                    for c in 0..l.nu {
                        g[v + l.nx + c] += h * w * d.lu[i][p][c];
                    }
                    if let Some(tv) = l.t_var {
                        g[tv] += dtau * w * d.l[i][p];
                    }
                }
            }
        }
        if let Some(m) = self.ocp.mayer {
            let e = self.endpoints(x);
            let mut ep = e.clone();
            for (j, var) in self.endpoint_vars.iter().enumerate() {
                if let Some(v) = var {
                    let h = 1e-6 * e.data[j].abs().max(1.0);
                    ep.data[j] = e.data[j] + h;
                    let fp = m(&ep);
                    ep.data[j] = e.data[j] - h;
                    let fm = m(&ep);
                    ep.data[j] = e.data[j];
                    g[*v] += (fp - fm) / (2.0 * h);
                }
            }
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        let d = self.points(x, false)?;
        for (i, l) in self.layouts.iter().enumerate() {
            let (nx, nu) = (l.nx, l.nu);
            let t_total = self.duration(i, x);
            for k in 0..l.segments {
                let h = t_total * (l.mesh[k + 1] - l.mesh[k]);
                let p0 = l.first_point(k);
                for (di, def) in l.table.defects.iter().enumerate() {
                    for r in 0..nx {
                        let mut s = 0.0;
                        for &(lp, a) in &def.states {
                            s += a * x[l.point_var(p0 + lp) + r];
                        }
                        for &(lp, b) in &def.rates {
                            s += h * b * d.f[i][p0 + lp][r];
                        }
                        c[l.row + k * l.rows_per_segment + di * nx + r] = s;
                    }
                }
                if l.linear_controls {
                    let base = l.row + k * l.rows_per_segment + l.table.defects.len() * nx;
                    for j in 0..nu {
                        let u = |p: usize| x[l.point_var(p) + nx + j];
                        c[base + j] = u(p0 + 1) - 0.5 * (u(p0) + u(p0 + 2));
                    }
                }
            }
            for p in 0..l.points {
                let r = l.path_row + p * l.ng;
                c[r..r + l.ng].copy_from_slice(&d.g[i][p]);
            }
        }
        let e = self.endpoints(x);
        let mut r = self.boundary_row;
        for b in &self.ocp.boundaries {
            let k = b.num_constraints();
            b.eval(&e, &mut c[r..r + k])?;
            r += k;
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac_structure.clone()
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let d = self.points(x, true)?;
        let mut k = 0;
        self.visit_jacobian(Some(&d), x, &mut |_, _, v| {
            values[k] = v;
            k += 1;
        });
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.hess_structure.clone())
    }
    fn hessian_values(&self, x: &[f64], sigma: f64, y: &[f64], values: &mut [f64]) -> EvalResult {
        let d = self.points(x, true)?;
        let mut out = values.iter_mut();
        let mut push = |v: f64| *out.next().expect("Hessian pattern and values agree") = v;
        for (i, l) in self.layouts.iter().enumerate() {
            let phase = self.ocp.phases[i].phase;
            let (nx, nu, ng) = (l.nx, l.nu, l.ng);
            let w = nx + nu;
            let t_total = self.duration(i, x);
            // Multiplier weights of f at each point (μ_p) and the cost weight of L.
            let mut mu = vec![vec![0.0; nx]; l.points];
            let mut lw = vec![0.0; l.points];
            for k in 0..l.segments {
                let h = t_total * (l.mesh[k + 1] - l.mesh[k]);
                let p0 = l.first_point(k);
                for (di, def) in l.table.defects.iter().enumerate() {
                    for &(lp, b) in &def.rates {
                        for r in 0..nx {
                            mu[p0 + lp][r] +=
                                y[l.row + k * l.rows_per_segment + di * nx + r] * h * b;
                        }
                    }
                }
                for &(lp, q) in &l.table.quadrature {
                    lw[p0 + lp] += h * q;
                }
            }
            // One w × w block per point, independent of the others: in parallel on long phases.
            let d: &PointData = &d;
            let block = |p: usize| -> Result<Vec<f64>, EvalError> {
                let nu_p = &y[l.path_row + p * ng..l.path_row + (p + 1) * ng];
                let base = [
                    &d.fx[i][p][..],
                    &d.fu[i][p][..],
                    &d.gx[i][p][..],
                    &d.gu[i][p][..],
                    &d.lx[i][p][..],
                    &d.lu[i][p][..],
                ];
                let v = l.point_var(p);
                let at = PointAt {
                    t: t_total * l.tau[p],
                    z: &x[v..v + w],
                    nx,
                    weights: (&mu[p], nu_p, sigma * lw[p]),
                    jacobians: base,
                };
                lagrangian_hessian_block(phase, &at)
            };
            let blocks = map_points(l.points, block);
            for b in blocks {
                let block = b?;
                for a in 0..w {
                    for c in 0..=a {
                        push(0.5 * (block[a * w + c] + block[c * w + a]));
                    }
                }
            }
            if l.t_var.is_some() {
                // μ and the cost weights are proportional to T: ∂²/∂T∂z = (1/T) ∂/∂z.
                for p in 0..l.points {
                    let g = {
                        let mut g = vec![0.0; w];
                        for c in 0..nx {
                            g[c] = (0..nx)
                                .map(|r| mu[p][r] * d.fx[i][p][r * nx + c])
                                .sum::<f64>()
                                + sigma * lw[p] * d.lx[i][p][c];
                        }
                        for c in 0..nu {
                            g[nx + c] = (0..nx)
                                .map(|r| mu[p][r] * d.fu[i][p][r * nu + c])
                                .sum::<f64>()
                                + sigma * lw[p] * d.lu[i][p][c];
                        }
                        g
                    };
                    for gc in g {
                        push(gc / t_total);
                    }
                }
                push(0.0);
            }
        }
        if !self.ocp.boundaries.is_empty() || self.ocp.mayer.is_some() {
            let hb = self.endpoint_hessian(x, sigma, y)?;
            let idx: Vec<usize> = (0..self.endpoint_vars.len())
                .filter(|&j| self.endpoint_vars[j].is_some())
                .collect();
            let len = self.endpoint_vars.len();
            for (a, &ja) in idx.iter().enumerate() {
                for &jb in &idx[..=a] {
                    push(0.5 * (hb[ja * len + jb] + hb[jb * len + ja]));
                }
            }
        }
        Ok(())
    }
    fn hessian_blocks(&self) -> Option<Vec<Vec<usize>>> {
        let mut blocks = Vec::new();
        for l in &self.layouts {
            for p in 0..l.points {
                let v = l.point_var(p);
                blocks.push((v..v + l.nx + l.nu).collect());
            }
        }
        Some(blocks)
    }
    fn variable_name(&self, j: usize) -> String {
        for (i, l) in self.layouts.iter().enumerate().rev() {
            if j >= l.var {
                if Some(j) == l.t_var {
                    return format!("T[phase {i}]");
                }
                let p = (j - l.var) / (l.nx + l.nu);
                let c = (j - l.var) % (l.nx + l.nu);
                return if c < l.nx {
                    format!("x{c}[phase {i}, point {p}]")
                } else {
                    format!("u{}[phase {i}, point {p}]", c - l.nx)
                };
            }
        }
        format!("x[{j}]")
    }
    fn constraint_name(&self, r: usize) -> String {
        if r >= self.boundary_row {
            return format!("boundary[{}]", r - self.boundary_row);
        }
        for (i, l) in self.layouts.iter().enumerate().rev() {
            if r >= l.path_row {
                let k = r - l.path_row;
                return format!(
                    "path{}[phase {i}, point {}]",
                    k % l.ng.max(1),
                    k / l.ng.max(1)
                );
            }
            if r >= l.row {
                let k = (r - l.row) / l.rows_per_segment;
                let q = (r - l.row) % l.rows_per_segment;
                return format!("defect{q}[phase {i}, segment {k}]");
            }
        }
        format!("c[{r}]")
    }
}

impl Transcription<'_, '_> {
    /// Hessian over the endpoint vector of σM + Σ yᵢbᵢ, by differences of the boundary
    /// Jacobians (and second differences of M).
    fn endpoint_hessian(&self, x: &[f64], sigma: f64, y: &[f64]) -> Result<Vec<f64>, EvalError> {
        let e = self.endpoints(x);
        let len = e.data.len();
        let mut hess = vec![0.0; len * len];
        let grad_b = |e: &Endpoints| -> Result<Vec<f64>, EvalError> {
            let mut g = vec![0.0; len];
            let mut row = self.boundary_row;
            for b in &self.ocp.boundaries {
                let k = b.num_constraints();
                let mut j = vec![0.0; k * len];
                b.jacobian(e, &mut j)?;
                for r in 0..k {
                    for c in 0..len {
                        g[c] += y[row + r] * j[r * len + c];
                    }
                }
                row += k;
            }
            Ok(g)
        };
        let mut ep = e.clone();
        if !self.ocp.boundaries.is_empty() {
            for j in 0..len {
                let h = 1e-4 * e.data[j].abs().max(1.0);
                ep.data[j] = e.data[j] + h;
                let gp = grad_b(&ep)?;
                ep.data[j] = e.data[j] - h;
                let gm = grad_b(&ep)?;
                ep.data[j] = e.data[j];
                for r in 0..len {
                    hess[r * len + j] += (gp[r] - gm[r]) / (2.0 * h);
                }
            }
        }
        if let Some(m) = self.ocp.mayer {
            for a in 0..len {
                for b in 0..=a {
                    let (ha, hb) = (
                        1e-4 * e.data[a].abs().max(1.0),
                        1e-4 * e.data[b].abs().max(1.0),
                    );
                    let mut val = |sa: f64, sb: f64| {
                        ep.data.copy_from_slice(&e.data);
                        ep.data[a] += sa * ha;
                        ep.data[b] += sb * hb;
                        m(&ep)
                    };
                    let d2 = (val(1.0, 1.0) - val(1.0, -1.0) - val(-1.0, 1.0) + val(-1.0, -1.0))
                        / (4.0 * ha * hb);
                    hess[a * len + b] += sigma * d2;
                    if a != b {
                        hess[b * len + a] += sigma * d2;
                    }
                }
            }
        }
        Ok(hess)
    }
}

/// Phases with at least this many collocation points are evaluated in parallel (rayon); below
/// it the threads cost more than they save (and the gait's parallel starts already fill the
/// cores on their coarse grids).
const PARALLEL_POINTS: usize = 32;

/// f(0), …, f(points − 1) in order, in parallel once a phase has [`PARALLEL_POINTS`].
fn map_points<T: Send>(points: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if points >= PARALLEL_POINTS {
        (0..points).into_par_iter().map(f).collect()
    } else {
        (0..points).map(f).collect()
    }
}

/// One collocation point as the Hessian sees it: time, (x, u), the multiplier weights
/// (μ of f, ν of g, σ·w of L) and the point's own exact Jacobians [f_x, f_u, g_x, g_u, L_x, L_u].
struct PointAt<'a> {
    t: f64,
    z: &'a [f64],
    nx: usize,
    weights: (&'a [f64], &'a [f64], f64),
    jacobians: [&'a [f64]; 6],
}

/// ∇²_(x,u) (μᵀf + νᵀg + σ w L) at one point (w × w, row-major, not yet symmetrised), by
/// differences of the exact first derivatives. Exact Jacobians: forward differences from the
/// point's own, w evaluations instead of 2w, relative error ~1e-7 — far below what the Newton
/// steps need (the gait takes the same iterations either way, in half the time); otherwise
/// central differences. f and g affine in u: their u–u block is zero and the u rows of the x
/// columns hold the u–x block, so only L is differenced along u.
fn lagrangian_hessian_block(phase: &dyn Phase, at: &PointAt) -> Result<Vec<f64>, EvalError> {
    let (nx, w) = (at.nx, at.z.len());
    let nu = w - nx;
    let (mu, nu_w, sw) = at.weights;
    let mut block = vec![0.0; w * w];
    let active = mu.iter().any(|m| *m != 0.0) || nu_w.iter().any(|m| *m != 0.0) || sw != 0.0;
    if !active {
        return Ok(block);
    }
    let mut e = PointEval::for_phase(phase);
    let (mut lx, mut lu) = (vec![0.0; nx], vec![0.0; nu]);
    let mut grad = |z: &[f64], out: &mut [f64]| -> EvalResult {
        phase.evaluate(at.t, &z[..nx], &z[nx..], true, &mut e)?;
        phase.lagrange_gradient(&z[..nx], &z[nx..], &mut lx, &mut lu);
        let jac = [&e.fx[..], &e.fu[..], &e.gx[..], &e.gu[..], &lx[..], &lu[..]];
        weighted_gradient(jac, at.weights, out);
        Ok(())
    };
    let (mut gp, mut gm) = (vec![0.0; w], vec![0.0; w]);
    let forward = phase.exact_jacobians();
    if forward {
        weighted_gradient(at.jacobians, at.weights, &mut gm);
    }
    let mut z = at.z.to_vec();
    let affine = phase.controls_affine();
    let columns = if affine { nx } else { w };
    for j in 0..columns {
        let h = if forward { 1e-7 } else { 1e-6 } * z[j].abs().max(1.0);
        let z0 = z[j];
        z[j] = z0 + h;
        grad(&z, &mut gp)?;
        if !forward {
            z[j] = z0 - h;
            grad(&z, &mut gm)?;
        }
        z[j] = z0;
        let span = if forward { h } else { 2.0 * h };
        for r in 0..w {
            block[r * w + j] = (gp[r] - gm[r]) / span;
        }
    }
    if affine {
        let (xs, us) = (&z[..nx], &z[nx..]);
        let lu0 = at.jacobians[5];
        let mut up = us.to_vec();
        for k in 0..nu {
            let h = 1e-6 * up[k].abs().max(1.0);
            up[k] += h;
            let (mut lxp, mut lup) = (vec![0.0; nx], vec![0.0; nu]);
            phase.lagrange_gradient(xs, &up, &mut lxp, &mut lup);
            up[k] = us[k];
            let j = nx + k;
            for r in 0..nx {
                block[r * w + j] = block[j * w + r];
            }
            for c in 0..nu {
                block[(nx + c) * w + j] = sw * (lup[c] - lu0[c]) / h;
            }
        }
    }
    Ok(block)
}

/// ∇_(x,u) (μᵀf + νᵀg + σ L) from the Jacobians [f_x, f_u, g_x, g_u, L_x, L_u] of one point
/// and the weights (μ, ν, σ).
fn weighted_gradient(jac: [&[f64]; 6], weights: (&[f64], &[f64], f64), out: &mut [f64]) {
    let [fx, fu, gx, gu, lx, lu] = jac;
    let (mu, nu, sw) = weights;
    let (nx, nuc, ng) = (lx.len(), lu.len(), nu.len());
    for c in 0..nx {
        out[c] = (0..nx).map(|r| mu[r] * fx[r * nx + c]).sum::<f64>()
            + (0..ng).map(|r| nu[r] * gx[r * nx + c]).sum::<f64>()
            + sw * lx[c];
    }
    for c in 0..nuc {
        out[nx + c] = (0..nx).map(|r| mu[r] * fu[r * nuc + c]).sum::<f64>()
            + (0..ng).map(|r| nu[r] * gu[r * nuc + c]).sum::<f64>()
            + sw * lu[c];
    }
}
