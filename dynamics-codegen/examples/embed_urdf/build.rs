use dynamics_codegen::urdf::UrdfOptions;

fn main() {
    dynamics_codegen::Builder::new()
        .model("../../../models/urdf/panda.urdf")
        // The second finger mimics the first: both welded, a 7-joint arm.
        .urdf_options(UrdfOptions {
            weld: vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()],
            ..UrdfOptions::default()
        })
        .compile()
        .unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(1)
        });
}
