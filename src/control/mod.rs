//! Control: the impedance element library, composed by superposition (thesis Eqn 2.3), with saturation and nullspace terms.
