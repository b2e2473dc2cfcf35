#!/usr/bin/env bash
# Same-process A/B of the generated biped between two generator revisions (not part of CI):
#   bash scripts/ab_generated.sh REV [MODEL.yaml]
# builds the `dynamics-codegen` CLI at REV (a git worktree) and at the working tree, generates
# the model with both, `include!`s both modules into one timing program and times
# 3000 interleaved batches of 200 calls of aba, impulse, constrained_dynamics and
# aba_derivatives, pinned to core 1. It prints each side's minimum, 10th percentile and median
# per call: on a shared machine the minimum of interleaved batches is the figure that
# repeats (docs/benchmarks.md, 2026-12-22).
set -euo pipefail
cd "$(dirname "$0")/.."
rev="${1:?usage: ab_generated.sh REV [MODEL.yaml]}"
model="$(realpath "${2:-models/five_link_biped.yaml}")"
root="$(pwd)"
tmp="$(mktemp -d)"
trap 'git worktree remove --force "$tmp/old" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git worktree add -q --detach "$tmp/old" "$rev"
(cd "$tmp/old" && CARGO_TARGET_DIR="$tmp/old-target" cargo build --release -q -p dynamics-codegen --bin dynamics-codegen)
cargo build --release -q -p dynamics-codegen --bin dynamics-codegen
mkdir -p "$tmp/harness/src"
"$tmp/old-target/release/dynamics-codegen" "$model" -o "$tmp/harness/src/before.rs"
./target/release/dynamics-codegen "$model" -o "$tmp/harness/src/after.rs"
module="$(sed -n 's/^pub mod \([a-z0-9_]*\) {$/\1/p' "$tmp/harness/src/after.rs" | head -1)"
cat > "$tmp/harness/Cargo.toml" <<EOF
[package]
name = "ab-harness"
version = "0.0.0"
edition = "2021"
[dependencies]
nalgebra = "0.35"
dynamics-model = { path = "$root/dynamics-model" }
[profile.release]
opt-level = 2
[workspace]
EOF
cp Cargo.lock "$tmp/harness/"
cat > "$tmp/harness/src/main.rs" <<EOF
#![allow(dead_code)]
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
mod before { include!("before.rs"); }
mod after { include!("after.rs"); }
use before::$module as a;
use after::$module as b;
const N: usize = a::NQ;
fn batch<R>(f: &dyn Fn() -> R) -> f64 {
    let t = Instant::now();
    for _ in 0..200 {
        black_box(f());
    }
    t.elapsed().as_nanos() as f64 / 200.0
}
fn report(name: &str, fa: &dyn Fn() -> f64, fb: &dyn Fn() -> f64) {
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..3000 {
        ta.push(fa());
        tb.push(fb());
    }
    let stats = |t: &mut Vec<f64>| {
        t.sort_by(|x, y| x.total_cmp(y));
        format!("min {:7.1}  p10 {:7.1}  median {:7.1} ns", t[0], t[t.len() / 10], t[t.len() / 2])
    };
    println!("{name:22} before: {}   after: {}", stats(&mut ta), stats(&mut tb));
}
fn main() {
    let q = SVector::<f64, N>::from_fn(|i, _| 0.3 * (i as f64 + 1.0).sin());
    let qd = SVector::<f64, N>::from_fn(|i, _| 0.8 * (i as f64 + 2.0).cos());
    let tau = SVector::<f64, N>::from_fn(|i, _| 4.0 * (i as f64 + 3.0).sin());
    let mut active = [false; a::NC];
    active[a::NC - 1] = true;
    report("aba", &|| batch(&|| a::aba(black_box(&q), black_box(&qd), black_box(&tau))),
        &|| batch(&|| b::aba(black_box(&q), black_box(&qd), black_box(&tau))));
    report("impulse", &|| batch(&|| a::impulse(black_box(&q), black_box(&qd), &active)),
        &|| batch(&|| b::impulse(black_box(&q), black_box(&qd), &active)));
    report("constrained_dynamics",
        &|| batch(&|| a::constrained_dynamics(black_box(&q), black_box(&qd), black_box(&tau), &active)),
        &|| batch(&|| b::constrained_dynamics(black_box(&q), black_box(&qd), black_box(&tau), &active)));
    report("aba_derivatives",
        &|| batch(&|| a::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau))),
        &|| batch(&|| b::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau))));
}
EOF
(cd "$tmp/harness" && cargo build --release -q)
taskset -c 1 "$tmp/harness/target/release/ab-harness"
