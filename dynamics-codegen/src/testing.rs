//! Random models for tests: trees with random branching, masses, lengths, joint types (revolute,
//! prismatic, fixed), planar or spatial, written as YAML so they go through the whole pipeline.

/// A small deterministic generator (xorshift64*), so test failures reproduce from the seed.
#[derive(Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }
}

fn list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// A random tree model as YAML. `links` movable links (plus the occasional fixed one).
pub fn random_model_yaml(seed: u64, links: usize, planar: bool) -> String {
    let mut r = Rng::new(seed);
    let mut y = format!(
        "name: random_{seed}\nplanar: {planar}\ngravity: {}\nlinks:\n",
        if planar {
            "[0.0, -9.81]".to_string()
        } else {
            list(&[0.3, -0.2, -9.81])
        }
    );
    let dim = if planar { 2 } else { 3 };
    let mut names: Vec<String> = Vec::new();
    let mut contacts = String::new();
    let mut k = 0;
    while names.len() < links {
        let name = format!("l{k}");
        let parent = if names.is_empty() {
            "world".to_string()
        } else if r.unit() < 0.6 {
            names.last().unwrap().clone()
        } else {
            names[r.below(names.len())].clone()
        };
        let fixed = !names.is_empty() && r.unit() < 0.1;
        let kind = if fixed {
            "fixed"
        } else if r.unit() < 0.25 {
            "prismatic"
        } else {
            "revolute"
        };
        let origin = r.vec(dim, -0.6, 0.6);
        let mut joint = format!("{{ name: j{k}, type: {kind}");
        if planar {
            joint += &format!(", origin: {}", list(&origin));
            if r.unit() < 0.5 {
                joint += &format!(", angle: {:?}", r.range(-1.5, 1.5));
            }
            if kind == "prismatic" {
                joint += &format!(", axis: {}", list(&r.vec(2, -1.0, 1.0)));
            }
        } else {
            joint += &format!(
                ", origin: {{ xyz: {}, rpy: {} }}",
                list(&origin),
                list(&r.vec(3, -1.5, 1.5))
            );
            if kind != "fixed" {
                let axis = if r.unit() < 0.5 {
                    let mut a = vec![0.0; 3];
                    a[r.below(3)] = if r.unit() < 0.5 { 1.0 } else { -1.0 };
                    a
                } else {
                    r.vec(3, -1.0, 1.0)
                };
                joint += &format!(", axis: {}", list(&axis));
            }
        }
        if kind != "fixed" && r.unit() < 0.2 {
            joint += ", actuated: false";
        }
        joint += " }";
        let mass = r.range(0.2, 5.0);
        let body = if r.unit() < 0.5 {
            let along = r.vec(dim, -1.0, 1.0);
            let shape = match r.below(4) {
                0 => format!(
                    "ellipsoid: {{ length: {:?}, radius: {:?} }}",
                    r.range(0.1, 0.8),
                    r.range(0.02, 0.2)
                ),
                1 => format!(
                    "cylinder: {{ length: {:?}, radius: {:?} }}",
                    r.range(0.1, 0.8),
                    r.range(0.02, 0.2)
                ),
                2 => format!("rod: {{ length: {:?} }}", r.range(0.1, 0.8)),
                _ => format!("box: {{ size: {} }}", list(&r.vec(dim, 0.05, 0.5))),
            };
            format!(
                "    mass: {mass:?}\n    shape: {{ {shape}, along: {} }}\n",
                list(&along)
            )
        } else if planar {
            format!(
                "    mass: {mass:?}\n    com: {}\n    inertia: {:?}\n",
                list(&r.vec(2, -0.3, 0.3)),
                r.range(0.01, 0.3)
            )
        } else {
            // a random rotation of random principal moments satisfying the triangle inequality
            let (a, b) = (r.range(0.01, 0.3), r.range(0.01, 0.3));
            let c = r.range((a - b).abs() + 0.005, a + b);
            let m = [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]];
            let ang = r.vec(3, -1.5, 1.5);
            let rot = crate::spatial::mat_mul(
                &crate::spatial::rotation_about([0.0, 0.0, 1.0], ang[2].sin(), ang[2].cos()),
                &crate::spatial::rotation_about([1.0, 0.0, 0.0], ang[0].sin(), ang[0].cos()),
            );
            let i = crate::spatial::mat_mul(
                &crate::spatial::mat_mul(&rot, &m),
                &crate::spatial::transpose(&rot),
            );
            format!(
                "    mass: {mass:?}\n    com: {}\n    inertia: {}\n",
                list(&r.vec(3, -0.3, 0.3)),
                list(&[i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]])
            )
        };
        y += &format!("  - name: {name}\n    parent: {parent}\n    joint: {joint}\n{body}");
        if r.unit() < 0.5 || names.len() + 1 == links {
            contacts += &format!(
                "  - {{ name: c{k}, link: {name}, point: {} }}\n",
                list(&r.vec(dim, -0.5, 0.5))
            );
        }
        if !fixed {
            names.push(name.clone());
        } else {
            // fixed links may carry children and contacts too
            names.push(name.clone());
        }
        k += 1;
    }
    if !contacts.is_empty() {
        y += "contacts:\n";
        y += &contacts;
    }
    y
}

/// A planar serial chain of `n` identical ellipsoid links hanging from a pin, with a tip contact
/// (the benchmark family: forward dynamics should grow linearly in `n`).
pub fn chain_model_yaml(n: usize) -> String {
    let mut y = format!("name: chain_{n}\nplanar: true\ngravity: [0.0, -9.81]\nlinks:\n");
    for i in 0..n {
        let parent = if i == 0 {
            "world".to_string()
        } else {
            format!("link{}", i - 1)
        };
        let origin = if i == 0 { "[0.0, 0.0]" } else { "[0.0, -0.3]" };
        y += &format!(
            "  - name: link{i}\n    parent: {parent}\n    joint: {{ name: joint{i}, type: revolute, origin: {origin} }}\n    mass: 1.0\n    shape: {{ ellipsoid: {{ length: 0.3, radius: 0.03 }}, along: [0.0, -1.0] }}\n"
        );
    }
    y += &format!(
        "contacts:\n  - {{ name: tip, link: link{}, point: [0.0, -0.3] }}\n",
        n - 1
    );
    y
}
