//! The hybrid walking model (phases, Collision Algorithm, Reduced Dynamics Algorithm, leg-swap
//! symmetry, gait constraints and cost), written against a trait that generated models
//! implement. Its contents arrive with the walking-gait issue; the crate exists now so that the
//! workspace has its final shape and dependency direction (biped-model → optimizer).
