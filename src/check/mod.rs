//! Checking: name resolution, units and the lint rules, each in its own file under `lints/`.
