fn main() {
    dynamics_codegen::Builder::new()
        .model("pendulum.yaml")
        .compile()
        .unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(1)
        });
}
