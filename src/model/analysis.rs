//! Task-space analysis at one pose: net stiffness, damping and endpoint inertia (thesis Eqns 4.2-4.7).
