//! Featherstone's spatial algebra (RBDA ch. 2), generic over the scalar.
//!
//! Motion vectors are `(ω, v)` and force vectors `(n, f)`, both in Plücker coordinates of a body
//! frame. A [`Transform`] `B_X_A` holds `E` (rotation taking A-coordinates to B-coordinates) and
//! `r` (B's origin in A-coordinates), so `X·(ω, v) = (Eω, E(v − r×ω))`.

use crate::scalar::Scalar;

pub type Vec3<S> = [S; 3];
pub type Mat3<S> = [[S; 3]; 3];
pub type Vec6<S> = [S; 6];
pub type Mat6<S> = [[S; 6]; 6];

pub fn c<S: Scalar>(v: f64) -> S {
    S::constant(v)
}

pub fn vec3<S: Scalar>(v: [f64; 3]) -> Vec3<S> {
    [c(v[0]), c(v[1]), c(v[2])]
}

pub fn mat3<S: Scalar>(m: [[f64; 3]; 3]) -> Mat3<S> {
    m.map(vec3)
}

pub fn zero3<S: Scalar>() -> Vec3<S> {
    [S::zero(); 3]
}

pub fn zero6<S: Scalar>() -> Vec6<S> {
    [S::zero(); 6]
}

pub fn add3<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> Vec3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub3<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> Vec3<S> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn scale3<S: Scalar>(s: S, a: Vec3<S>) -> Vec3<S> {
    [s * a[0], s * a[1], s * a[2]]
}

pub fn dot3<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> Vec3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn mat_vec<S: Scalar>(m: &Mat3<S>, v: Vec3<S>) -> Vec3<S> {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

pub fn mat_t_vec<S: Scalar>(m: &Mat3<S>, v: Vec3<S>) -> Vec3<S> {
    let mut out = zero3();
    for (i, o) in out.iter_mut().enumerate() {
        *o = m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2];
    }
    out
}

pub fn mat_mul<S: Scalar>(a: &Mat3<S>, b: &Mat3<S>) -> Mat3<S> {
    let mut out = [[S::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

pub fn transpose<S: Scalar>(a: &Mat3<S>) -> Mat3<S> {
    let mut out = *a;
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[j][i];
        }
    }
    out
}

/// The skew matrix `[a]×` with `[a]× b = a × b`.
pub fn skew<S: Scalar>(a: Vec3<S>) -> Mat3<S> {
    let z = S::zero();
    [[z, -a[2], a[1]], [a[2], z, -a[0]], [-a[1], a[0], z]]
}

pub fn identity3<S: Scalar>() -> Mat3<S> {
    mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
}

/// Rotation matrix (columns: rotated axes) for angle `q` about the unit axis `a`. Coordinate
/// axes get the elementary matrix so that every structural 0 and 1 survives symbolically.
pub fn rotation_about<S: Scalar>(a: [f64; 3], sq: S, cq: S) -> Mat3<S> {
    let one = S::one();
    let z = S::zero();
    for k in 0..3 {
        if a[k].abs() == 1.0 && a[(k + 1) % 3] == 0.0 && a[(k + 2) % 3] == 0.0 {
            let s = if a[k] > 0.0 { sq } else { -sq };
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let mut m = [[z; 3]; 3];
            m[k][k] = one;
            m[i][i] = cq;
            m[j][j] = cq;
            m[i][j] = -s;
            m[j][i] = s;
            return m;
        }
    }
    // Rodrigues: R = cI + s[a]× + (1 − c) a aᵀ
    let av: Vec3<S> = vec3(a);
    let k = skew(av);
    let omc = one - cq;
    let mut m = [[z; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let d = if i == j { cq } else { z };
            m[i][j] = d + sq * k[i][j] + omc * av[i] * av[j];
        }
    }
    m
}

/// Plücker transform `B_X_A`.
#[derive(Clone, Copy, Debug)]
pub struct Transform<S> {
    /// Rotation from A- to B-coordinates.
    pub e: Mat3<S>,
    /// Origin of B in A-coordinates.
    pub r: Vec3<S>,
}

impl<S: Scalar> Transform<S> {
    pub fn identity() -> Self {
        Transform {
            e: identity3(),
            r: zero3(),
        }
    }

    /// From a pose of frame B in frame A: B's axes as columns `rot` and origin `pos` (A-coords).
    pub fn from_pose(rot: &Mat3<S>, pos: Vec3<S>) -> Self {
        Transform {
            e: transpose(rot),
            r: pos,
        }
    }

    /// `C_X_A = C_X_B · B_X_A` with `self = C_X_B`.
    pub fn compose(&self, b_x_a: &Transform<S>) -> Transform<S> {
        Transform {
            e: mat_mul(&self.e, &b_x_a.e),
            r: add3(b_x_a.r, mat_t_vec(&b_x_a.e, self.r)),
        }
    }

    pub fn apply_motion(&self, m: &Vec6<S>) -> Vec6<S> {
        let w = [m[0], m[1], m[2]];
        let v = [m[3], m[4], m[5]];
        let ew = mat_vec(&self.e, w);
        let ev = mat_vec(&self.e, sub3(v, cross(self.r, w)));
        [ew[0], ew[1], ew[2], ev[0], ev[1], ev[2]]
    }

    /// `A_X_B* f` (the transpose for forces): a force in B-coordinates expressed in A.
    pub fn apply_force_transpose(&self, f: &Vec6<S>) -> Vec6<S> {
        let n = mat_t_vec(&self.e, [f[0], f[1], f[2]]);
        let lin = mat_t_vec(&self.e, [f[3], f[4], f[5]]);
        let n = add3(n, cross(self.r, lin));
        [n[0], n[1], n[2], lin[0], lin[1], lin[2]]
    }

    /// `A_X_B m`: a motion in B-coordinates expressed in A (the inverse transform).
    pub fn apply_motion_inverse(&self, m: &Vec6<S>) -> Vec6<S> {
        let w = mat_t_vec(&self.e, [m[0], m[1], m[2]]);
        let v = mat_t_vec(&self.e, [m[3], m[4], m[5]]);
        let v = add3(v, cross(self.r, w));
        [w[0], w[1], w[2], v[0], v[1], v[2]]
    }

    /// The 6×6 motion-transform matrix.
    pub fn matrix(&self) -> Mat6<S> {
        let mut x = [[S::zero(); 6]; 6];
        let erx = mat_mul(&self.e, &skew(self.r));
        for i in 0..3 {
            for j in 0..3 {
                x[i][j] = self.e[i][j];
                x[i + 3][j + 3] = self.e[i][j];
                x[i + 3][j] = -erx[i][j];
            }
        }
        x
    }
}

/// Spatial cross product for motions `v ×m m`.
pub fn cross_motion<S: Scalar>(v: &Vec6<S>, m: &Vec6<S>) -> Vec6<S> {
    let w = [v[0], v[1], v[2]];
    let vl = [v[3], v[4], v[5]];
    let mw = [m[0], m[1], m[2]];
    let mv = [m[3], m[4], m[5]];
    let a = cross(w, mw);
    let b = add3(cross(w, mv), cross(vl, mw));
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

/// Spatial cross product for forces `v ×* f`.
pub fn cross_force<S: Scalar>(v: &Vec6<S>, f: &Vec6<S>) -> Vec6<S> {
    let w = [v[0], v[1], v[2]];
    let vl = [v[3], v[4], v[5]];
    let n = [f[0], f[1], f[2]];
    let fl = [f[3], f[4], f[5]];
    let a = add3(cross(w, n), cross(vl, fl));
    let b = cross(w, fl);
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

pub fn add6<S: Scalar>(a: &Vec6<S>, b: &Vec6<S>) -> Vec6<S> {
    std::array::from_fn(|i| a[i] + b[i])
}

pub fn sub6<S: Scalar>(a: &Vec6<S>, b: &Vec6<S>) -> Vec6<S> {
    std::array::from_fn(|i| a[i] - b[i])
}

pub fn scale6<S: Scalar>(s: S, a: &Vec6<S>) -> Vec6<S> {
    std::array::from_fn(|i| s * a[i])
}

pub fn dot6<S: Scalar>(a: &Vec6<S>, b: &Vec6<S>) -> S {
    let mut acc = a[0] * b[0];
    for i in 1..6 {
        acc = acc + a[i] * b[i];
    }
    acc
}

pub fn mat6_vec<S: Scalar>(m: &Mat6<S>, v: &Vec6<S>) -> Vec6<S> {
    std::array::from_fn(|i| dot6(&m[i], v))
}

/// Rigid-body inertia about a frame origin: mass `m`, first moment `h = m c` and rotational
/// inertia `ibar` about the origin (RBDA eq. 2.63).
#[derive(Clone, Copy, Debug)]
pub struct RigidInertia<S> {
    pub m: S,
    pub h: Vec3<S>,
    pub ibar: Mat3<S>,
}

impl<S: Scalar> RigidInertia<S> {
    /// From mass, centre of mass and inertia about the centre of mass.
    pub fn from_com(m: f64, com: [f64; 3], icom: [[f64; 3]; 3]) -> Self {
        let c3: Vec3<S> = vec3(com);
        let mm = S::constant(m);
        let cx = skew(c3);
        let cxcx = mat_mul(&cx, &cx);
        let ic: Mat3<S> = mat3(icom);
        let mut ibar = ic;
        for i in 0..3 {
            for j in 0..3 {
                ibar[i][j] = ic[i][j] - mm * cxcx[i][j];
            }
        }
        RigidInertia {
            m: mm,
            h: scale3(mm, c3),
            ibar,
        }
    }

    pub fn zero() -> Self {
        RigidInertia {
            m: S::zero(),
            h: zero3(),
            ibar: [[S::zero(); 3]; 3],
        }
    }

    pub fn add(&self, o: &Self) -> Self {
        let mut ibar = self.ibar;
        for i in 0..3 {
            for j in 0..3 {
                ibar[i][j] = ibar[i][j] + o.ibar[i][j];
            }
        }
        RigidInertia {
            m: self.m + o.m,
            h: add3(self.h, o.h),
            ibar,
        }
    }

    /// `I v`: the momentum of the body moving with `v`.
    pub fn apply(&self, v: &Vec6<S>) -> Vec6<S> {
        let w = [v[0], v[1], v[2]];
        let vl = [v[3], v[4], v[5]];
        let n = add3(mat_vec(&self.ibar, w), cross(self.h, vl));
        let f = sub3(scale3(self.m, vl), cross(self.h, w));
        [n[0], n[1], n[2], f[0], f[1], f[2]]
    }

    /// `X^T I X` with `x = B_X_A` and `self` expressed in B: the same inertia expressed in A.
    pub fn transform_to_parent(&self, x: &Transform<S>) -> Self {
        let et = transpose(&x.e);
        let hd = mat_vec(&et, self.h);
        let rot = mat_mul(&mat_mul(&et, &self.ibar), &x.e);
        let rx = skew(x.r);
        let hx = skew(hd);
        let a = mat_mul(&hx, &rx);
        let b = mat_mul(&rx, &hx);
        let rr = mat_mul(&rx, &rx);
        let mut ibar = rot;
        for i in 0..3 {
            for j in 0..3 {
                ibar[i][j] = rot[i][j] - a[i][j] - b[i][j] - self.m * rr[i][j];
            }
        }
        RigidInertia {
            m: self.m,
            h: add3(hd, scale3(self.m, x.r)),
            ibar,
        }
    }

    pub fn matrix(&self) -> Mat6<S> {
        let mut out = [[S::zero(); 6]; 6];
        let hx = skew(self.h);
        for i in 0..3 {
            for j in 0..3 {
                out[i][j] = self.ibar[i][j];
                out[i][j + 3] = hx[i][j];
                out[i + 3][j] = -hx[i][j];
            }
            out[i + 3][i + 3] = self.m;
        }
        out
    }
}

/// `X^T A X` for a 6×6 articulated inertia `a` in B-coordinates and `x = B_X_A`.
pub fn congruence<S: Scalar>(a: &Mat6<S>, x: &Transform<S>) -> Mat6<S> {
    let xm = x.matrix();
    // ax = A X
    let mut ax = [[S::zero(); 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let mut acc = S::zero();
            for k in 0..6 {
                acc = acc + a[i][k] * xm[k][j];
            }
            ax[i][j] = acc;
        }
    }
    let mut out = [[S::zero(); 6]; 6];
    for i in 0..6 {
        for j in i..6 {
            let mut acc = S::zero();
            for k in 0..6 {
                acc = acc + xm[k][i] * ax[k][j];
            }
            out[i][j] = acc;
            out[j][i] = acc;
        }
    }
    out
}
