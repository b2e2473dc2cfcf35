//! Model-agnostic nonlinear programming: the NLP interface, a sparse SQP on faer's LDLᵀ, and
//! direct collocation (Hermite–Simpson, trapezoidal) over multi-phase problems. It knows nothing
//! of robots. Its contents arrive with the SQP and collocation issues.
