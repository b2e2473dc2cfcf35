//! The benchmark chain of `n` links (`testing::chain_model_yaml`) as a YAML file, for tools that
//! need it on disk (scripts/pinocchio_bench.sh exports it to URDF):
//! `cargo run -p dynamics-codegen --example chain_yaml -- 10 > chain_10.yaml`.
fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse::<usize>().ok())
        .filter(|&n| n > 0);
    match n {
        Some(n) => print!("{}", dynamics_codegen::testing::chain_model_yaml(n)),
        None => {
            eprintln!("usage: chain_yaml N (a positive number of links)");
            std::process::exit(2);
        }
    }
}
