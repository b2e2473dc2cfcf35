//! Compiles the floating-base variant (`<module>_floating`) of every `models/*.yaml`: the
//! walking model needs the free robot for impacts and the stance foot's reaction. A crate of
//! its own beside `biped-robots`, so that cargo compiles the two in parallel (a model edit
//! costs the larger of the two, not their sum).

use std::path::PathBuf;

fn main() {
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    // From the workspace root, so that each module's SOURCE reads `models/<name>.yaml`.
    std::env::set_current_dir("..").expect("the workspace root");
    println!("cargo:rerun-if-changed=../models");
    let built = dynamics_codegen::Builder::new()
        .out_dir(&out_dir)
        .cargo_directives(false)
        .floating_only(true)
        .models_in("models")
        .and_then(|b| b.compile())
        .and_then(|compiled| {
            for c in &compiled {
                println!("cargo:rerun-if-changed=../{}", c.source.display());
            }
            let registry = dynamics_codegen::registry_source(&compiled);
            dynamics_codegen::write_if_changed(&out_dir.join("registry.rs"), &registry)
        });
    if let Err(e) = built {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
