//! The element kinds, listed once for both sides of the pipeline.
//!
//! An element kind is one module on each side: `check/elements/<kind>.rs` (its keyword, its
//! properties with their types and units, how it resolves and lowers, and what statements and
//! lints see of it) and `control/elements/<kind>.rs` (its parameters, gains, law and size
//! checks). This file is the only list of them: `check/elements` and `control/elements` expand
//! the two lists below into their module declarations, their enums and one dispatch each.
//! Adding a kind: write the two modules and add a row to each list here.
//!
//! Everything the rest of the pipeline asks of a kind is an item of the kind's trait, with no
//! default: `check::elements::ElementDef` (its keyword, properties, gains, reference, stability
//! inputs, how it holds its arm, how it lowers) and `control::ElementLaw` (its checks and law,
//! the pose or joint reference the sequencer writes, whether it needs force feedback, the task
//! stiffness it holds or reflects). So a new kind that leaves a question out does not compile
//! (the `compile_fail` doctest on `ElementLaw` shows it), and the generated dispatch asks every
//! kind; nothing outside it matches on a kind.
//!
//! Names: a check kind is a script keyword and a `program::ElementKind` variant; a control kind
//! is a law, a `control::ElementKind` variant, and its `NAME` is what `imp compile --emit json`
//! prints. A keyword lowers to the law of the same name where there is one (`cartesian`,
//! `joint`, `field`, `wrench`); `force` lowers to `force-tracking`; otherwise its check module says which (`spring` → `two-frame`,
//! `wall` → `field` with a plane, `nullspace` → `nullspace-projection` or `impedance-nullspace`
//! by its `method`, `inertia` → `inertia-shaping`).
//!
//! The rule between the sides: the program (check's output IR) holds each kind's own plain data
//! (SI values, references as written, saturation as `program::Saturation`), never a control
//! type; the kind's check module lowers that data to control's plain-data `ElementKind` and
//! `ElementParams` (`check::elements::ElementDef::lower`). Check may name control's types;
//! control never names a check type.

/// The check side, one row per keyword, in the order the help text lists them:
/// `module: Variant(its IR type);` (the module is `check/elements/<module>.rs`).
macro_rules! check_kinds {
    ($cb:ident) => {
        $cb! {
            cartesian: Cartesian(CartesianSpring);
            joint: Joint(JointSpring);
            spring: Spring(FrameSpring);
            nullspace: Nullspace(NullspaceSpring);
            wall: Wall(Wall);
            field: Field(Field);
            inertia: InertiaShaping(InertiaShaping);
            wrench: Wrench(WrenchElement);
            force: ForceTracking(ForceElement);
        }
    };
}

/// The control side: its modules (`control/elements/<module>.rs`; one may hold several laws),
/// then one row per law: `Variant { where it acts } => its law type;`.
macro_rules! control_kinds {
    ($cb:ident) => {
        $cb! {
            mods: cartesian, joint, two_frame, field, nullspace, inertia_shaping, wrench, force;
            /// A Cartesian 6-D spring-damper at a frame.
            Cartesian { frame } => CartesianSpringDamper;
            /// A joint spring-damper on a chain.
            Joint { chain } => JointSpringDamper;
            /// A spring-damper between two frames.
            TwoFrame { frame_a, frame_b } => TwoFrameSpring;
            /// A unilateral wall or spherical field at a frame.
            Field { frame } => UnilateralField;
            /// A joint impedance projected into the nullspace of the frame's task.
            NullspaceProjection { frame } => NullspaceProjection;
            /// The impedance-based nullspace stiffness of the frame's task.
            ImpedanceNullspace { frame } => ImpedanceNullspace;
            /// Inertia shaping with force feedback at a frame.
            InertiaShaping { frame } => InertiaShaping;
            /// A constant wrench at a frame.
            Wrench { frame } => ConstantWrench;
            /// Force tracking: moves another element's reference so the tip force tracks a target.
            ForceTracking { frame } => ForceTracking;
        }
    };
}

pub(crate) use {check_kinds, control_kinds};
