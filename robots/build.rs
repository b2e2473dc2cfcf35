//! Compiles every `models/*.yaml` of the workspace into `OUT_DIR`, plus a registry of them all.
//! A crate of its own, so that editing the rest of the project does not recompile the generated
//! code; their floating-base variants are the crate `biped-robots-floating`, which cargo builds
//! in parallel with this one. Conformance cases are compiled by their test.

use std::path::PathBuf;

fn main() {
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=build.rs");
    // From the workspace root, so that each module's SOURCE (and every message) reads
    // `models/<name>.yaml`; cargo reads rerun-if-changed paths relative to this crate.
    std::env::set_current_dir("..").expect("the workspace root");
    println!("cargo:rerun-if-changed=../models");
    let mut compiled = match dynamics_codegen::Builder::new()
        .out_dir(&out_dir)
        .cargo_directives(false)
        .models_in("models")
    {
        Ok(b) => b.compile().unwrap_or_else(|e| fail(&e)),
        Err(e) => fail(&e),
    };
    for c in &compiled {
        println!("cargo:rerun-if-changed=../{}", c.source.display());
    }
    // `--features bench-models`: serial chains for the scaling benchmarks (derivatives up to
    // 20 links; beyond that the derivative code is large and not benchmarked)
    if std::env::var_os("CARGO_FEATURE_BENCH_MODELS").is_some() {
        for n in [2, 5, 10, 20, 50] {
            let path = out_dir.join(format!("chain_{n}.yaml"));
            let yaml = dynamics_codegen::testing::chain_model_yaml(n);
            dynamics_codegen::write_if_changed(&path, &yaml).unwrap_or_else(|e| fail(&e));
            let chain = dynamics_codegen::Builder::new()
                .out_dir(&out_dir)
                .derivatives(n <= 20)
                .model_as(&path, &format!("chain_{n}"))
                .compile()
                .unwrap_or_else(|e| fail(&e));
            compiled.extend(chain);
        }
        // both derivative algorithms on the same chains, for the benchmark that sets the
        // default's threshold (DerivativeAlgorithm::Auto)
        for n in [5, 10, 20] {
            let path = out_dir.join(format!("chain_{n}.yaml"));
            for (suffix, a) in [
                (
                    "forward_mode",
                    dynamics_codegen::DerivativeAlgorithm::ForwardMode,
                ),
                ("rnea_minv", dynamics_codegen::DerivativeAlgorithm::RneaMinv),
                ("unrolled", dynamics_codegen::DerivativeAlgorithm::Unrolled),
            ]
            .into_iter()
            // the unrolled solves grow as n³: not built for the 20-link chain
            .filter(|(suffix, _)| n <= 10 || *suffix != "unrolled")
            {
                let chain = dynamics_codegen::Builder::new()
                    .out_dir(&out_dir)
                    .derivative_algorithm(a)
                    .model_as(&path, &format!("chain_{n}_{suffix}"))
                    .compile()
                    .unwrap_or_else(|e| fail(&e));
                compiled.extend(chain);
            }
        }
        // The biped with one libm `sin_cos` per joint, beside the default batched one
        // (Trigonometry), for the benchmark that compares them in one run.
        compiled.extend(
            dynamics_codegen::Builder::new()
                .out_dir(&out_dir)
                .trigonometry(dynamics_codegen::Trigonometry::Libm)
                .model_as("models/five_link_biped.yaml", "five_link_biped_libm_trig")
                .compile()
                .unwrap_or_else(|e| fail(&e)),
        );
        // Robots from URDF (models/urdf/, issue 18), all with derivatives: the Panda (its
        // fingers, one mimicking the other, welded), Solo-12 free-floating on four feet.
        let urdf = |file: &str, o: dynamics_codegen::urdf::UrdfOptions| {
            dynamics_codegen::Builder::new()
                .out_dir(&out_dir)
                .cargo_directives(false)
                .urdf_options(o)
                .model(format!("models/urdf/{file}"))
                .compile()
                .unwrap_or_else(|e| fail(&e))
        };
        compiled.extend(urdf(
            "panda.urdf",
            dynamics_codegen::urdf::UrdfOptions {
                weld: vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()],
                ..Default::default()
            },
        ));
        compiled.extend(urdf(
            "solo12.urdf",
            dynamics_codegen::urdf::UrdfOptions {
                floating: true,
                contacts: ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
                    .map(dynamics_codegen::urdf::UrdfContact::at_origin)
                    .to_vec(),
                ..Default::default()
            },
        ));
        // The G1 humanoid (35 dofs) from its URDF and the overlay beside it.
        let g1 = dynamics_codegen::urdf::UrdfOptions::from_overlay_file(
            "models/urdf/g1_29dof.overlay.yaml",
        )
        .unwrap_or_else(|e| fail(&e.into()));
        compiled.extend(urdf("g1_29dof.urdf", g1));
    }
    let registry = dynamics_codegen::registry_source(&compiled);
    dynamics_codegen::write_if_changed(&out_dir.join("registry.rs"), &registry)
        .unwrap_or_else(|e| fail(&e));
}

fn fail(e: &dynamics_codegen::Error) -> ! {
    eprintln!("error: {e}");
    std::process::exit(1);
}
