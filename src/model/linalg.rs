//! Dense linear algebra the controllers need: pseudo-inverse, condition number, endpoint inertia.
