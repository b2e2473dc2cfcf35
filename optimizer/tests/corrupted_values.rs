//! No `Nlp` value can make the solver panic or hang (issue 17, item 4): each problem of the
//! suite is wrapped so that its callbacks return NaN, ±∞, 1e300, derivatives of the wrong
//! sign or plain garbage at some calls (chosen by a seeded generator), and every solve, with
//! both algorithms and both Hessian modes, must come back with a status and, unless it
//! succeeded, a message.
mod common;

use common::Dense;
use optimizer::{solve, Algorithm, EvalError, EvalResult, Nlp, SolverOptions, Status};
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug)]
enum Corruption {
    /// NaN in one entry of every k-th call of any callback.
    NanEvery(u64),
    /// +∞ / −∞ alternately in the values of every k-th call.
    InfinityEvery(u64),
    /// 1e300 in one entry of every k-th call.
    HugeEvery(u64),
    /// Gradient and Jacobian with the wrong sign (derivatives of −f, −c).
    WrongSignDerivatives,
    /// The Hessian with the wrong sign.
    WrongSignHessian,
    /// Uniform garbage in [−1e6, 1e6] for every derivative entry of every k-th call.
    GarbageEvery(u64),
}

struct Corrupted<'a> {
    inner: &'a Dense,
    how: Corruption,
    /// Calls so far and the generator's state (the solver calls from one thread).
    calls: Mutex<(u64, u64)>,
}

impl<'a> Corrupted<'a> {
    fn new(inner: &'a Dense, how: Corruption, seed: u64) -> Self {
        Self {
            inner,
            how,
            calls: Mutex::new((0, seed)),
        }
    }
    /// Applies the corruption to `values` (derivatives when `derivative`).
    fn spoil(&self, values: &mut [f64], derivative: bool, hessian: bool) {
        if values.is_empty() {
            return;
        }
        let mut g = self.calls.lock().unwrap();
        g.0 += 1;
        // xorshift64
        g.1 ^= g.1 << 13;
        g.1 ^= g.1 >> 7;
        g.1 ^= g.1 << 17;
        let (call, r) = (g.0, g.1);
        let at = (r % values.len() as u64) as usize;
        match self.how {
            Corruption::NanEvery(k) if call % k == 0 => values[at] = f64::NAN,
            Corruption::InfinityEvery(k) if call % k == 0 => {
                values[at] = if call % (2 * k) == 0 {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }
            }
            Corruption::HugeEvery(k) if call % k == 0 => values[at] = 1e300,
            Corruption::WrongSignDerivatives if derivative && !hessian => {
                values.iter_mut().for_each(|v| *v = -*v)
            }
            Corruption::WrongSignHessian if hessian => values.iter_mut().for_each(|v| *v = -*v),
            Corruption::GarbageEvery(k) if derivative && call % k == 0 => {
                let mut s = r;
                for v in values.iter_mut() {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    *v = (s as f64 / u64::MAX as f64 - 0.5) * 2e6;
                }
            }
            _ => {}
        }
    }
}

impl Nlp for Corrupted<'_> {
    crate::forward_declaration!();
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        let mut f = [self.inner.objective(x)?];
        self.spoil(&mut f, false, false);
        Ok(f[0])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.inner.gradient(x, g)?;
        self.spoil(g, true, false);
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        self.inner.constraints(x, c)?;
        self.spoil(c, false, false);
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> EvalResult {
        self.inner.jacobian_values(x, v)?;
        self.spoil(v, true, false);
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.inner.hessian_structure()
    }
    fn hessian_values(&self, x: &[f64], s: f64, y: &[f64], v: &mut [f64]) -> EvalResult {
        self.inner.hessian_values(x, s, y, v)?;
        self.spoil(v, true, true);
        Ok(())
    }
}

#[test]
fn corrupted_values_give_a_status_never_a_panic() {
    let mut problems = common::hs::all();
    problems.extend(common::hs_extended::all());
    let corruptions = [
        Corruption::NanEvery(7),
        Corruption::InfinityEvery(5),
        Corruption::HugeEvery(6),
        Corruption::WrongSignDerivatives,
        Corruption::WrongSignHessian,
        Corruption::GarbageEvery(3),
    ];
    let mut runs = 0;
    let mut statuses = std::collections::BTreeMap::<String, usize>::new();
    let mut slowest = (Duration::ZERO, String::new());
    for (k, p) in problems.iter().enumerate() {
        for (c, &how) in corruptions.iter().enumerate() {
            for algorithm in [Algorithm::Sqp, Algorithm::InteriorPoint] {
                for exact in [true, false] {
                    let nlp = Corrupted::new(p, how, 0x9e37_79b9_7f4a_7c15 ^ (k * 31 + c) as u64);
                    let opts = SolverOptions {
                        print_level: 0,
                        algorithm,
                        exact_hessian: exact,
                        max_iter: 300,
                        max_time: Duration::from_secs(20),
                        ..Default::default()
                    };
                    let only = std::env::var("CORRUPT_ONLY").ok();
                    if only
                        .is_some_and(|o| o != format!("{} {how:?} {algorithm:?} {exact}", p.name))
                    {
                        continue;
                    }
                    let opts = SolverOptions {
                        print_level: std::env::var("CORRUPT_PRINT")
                            .map_or(0, |v| v.parse().unwrap()),
                        ..opts
                    };
                    if std::env::var("CORRUPT_TRACE").is_ok() {
                        eprintln!("{} {how:?} {algorithm:?} exact {exact}", p.name);
                    }
                    let t = Instant::now();
                    // In a thread of its own, so that a loop that never checks max_time fails
                    // the test instead of hanging it (hs001 with a gradient entry of 1e300 once
                    // looped in the interior point's line search with α underflowed to 0).
                    let (tx, rx) = std::sync::mpsc::channel();
                    let r = std::thread::scope(|scope| {
                        let nlp = &nlp;
                        let opts = &opts;
                        scope.spawn(move || {
                            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                                solve(nlp, opts)
                            }));
                            let _ = tx.send(r);
                        });
                        rx.recv_timeout(Duration::from_secs(60))
                            .unwrap_or_else(|_| {
                                eprintln!(
                                    "{} with {how:?}, {algorithm:?} exact {exact} hangs",
                                    p.name
                                );
                                std::process::exit(1)
                            })
                            .unwrap_or_else(|_| {
                                panic!(
                                    "{} with {how:?}, {algorithm:?} exact {exact} panicked",
                                    p.name
                                )
                            })
                    });
                    let took = t.elapsed();
                    if took > slowest.0 {
                        slowest = (took, format!("{} {how:?} {algorithm:?} {exact}", p.name));
                    }
                    assert!(
                        r.status.is_success() || !r.message.is_empty(),
                        "{} {how:?} {algorithm:?}: {:?} without a message",
                        p.name,
                        r.status
                    );
                    assert!(
                        r.status != Status::Timeout,
                        "{} {how:?} {algorithm:?} exact {exact}: ran to max_time",
                        p.name
                    );
                    *statuses.entry(format!("{:?}", r.status)).or_default() += 1;
                    runs += 1;
                }
            }
        }
    }
    println!(
        "{runs} corrupted solves: {statuses:?}; slowest {:?} ({})",
        slowest.0, slowest.1
    );
}
