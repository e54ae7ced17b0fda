//! The trace's columns: one table names every column and says where its value comes from, so
//! the header and the rows cannot fall out of order.

use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use crate::model::{Model, linalg::calc_condition_number};
use crate::runtime::sequencer::ScheduleData;

/// Where one trace column's value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    /// Joint position, velocity or torque of a degree of freedom.
    Q(usize),
    Qd(usize),
    Tau(usize),
    /// Tip position of an arm along an axis (0 = x).
    Tip {
        arm: usize,
        axis: usize,
    },
    /// Reference x0 of the arm's first Cartesian element along an axis (NaN while it is off).
    Reference {
        arm: usize,
        axis: usize,
    },
    /// Condition number of the arm's tip Jacobian.
    Condition {
        arm: usize,
    },
    Probe(usize),
    /// An input's value (`axis` `None`), or a coordinate of a pose input; NaN before the first.
    Input {
        input: usize,
        axis: Option<usize>,
    },
    /// How old an input's newest value is, s (NaN before the first).
    InputAge(usize),
}

/// The trace's columns for one schedule: their names and sources, in row order.
pub struct Columns {
    names: Vec<String>,
    sources: Vec<Source>,
    /// The first Cartesian element of each arm: its reference is the arm's x0.
    arm_refs: Vec<Option<usize>>,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Columns {
    /// The table: every degree of freedom's q, qd and tau, then per arm its tip x, y, z, its
    /// reference x0.x, x0.y, x0.z and its condition number, then every probe, then every input
    /// (`input.NAME`, or `input.NAME.x .y .z` for a pose) and its age (`input.NAME.age`).
    pub fn new(schedule: &Schedule, model: &Model) -> Columns {
        let mut table: Vec<(String, Source)> = Vec::new();
        let dofs = model.dof_names();
        table.extend(
            dofs.iter()
                .enumerate()
                .map(|(i, n)| (format!("q.{n}"), Source::Q(i))),
        );
        table.extend(
            dofs.iter()
                .enumerate()
                .map(|(i, n)| (format!("qd.{n}"), Source::Qd(i))),
        );
        table.extend(
            dofs.iter()
                .enumerate()
                .map(|(i, n)| (format!("tau.{n}"), Source::Tau(i))),
        );
        for (arm, a) in schedule.arms.iter().enumerate() {
            for (axis, ax) in AXES.iter().enumerate() {
                table.push((format!("{}.{ax}", a.name), Source::Tip { arm, axis }));
            }
            for (axis, ax) in AXES.iter().enumerate() {
                table.push((
                    format!("{}.x0.{ax}", a.name),
                    Source::Reference { arm, axis },
                ));
            }
            table.push((format!("{}.cond", a.name), Source::Condition { arm }));
        }
        for (i, p) in schedule.probes.iter().enumerate() {
            table.push((format!("probe.{}", p.name.node), Source::Probe(i)));
        }
        for c in crate::runtime::sequencer::input_channels(schedule) {
            let (input, axis) = (c.input, c.axis);
            table.push((format!("input.{}", c.name), Source::Input { input, axis }));
        }
        for (i, d) in schedule.inputs.iter().enumerate() {
            table.push((format!("input.{}.age", d.name.node), Source::InputAge(i)));
        }
        let arm_refs = (0..schedule.arms.len())
            .map(|ai| {
                schedule
                    .elements
                    .iter()
                    .position(|e| e.arm == Some(ai) && e.initial.pose_impedance().is_some())
            })
            .collect();
        let (names, sources) = table.into_iter().unzip();
        Columns {
            names,
            sources,
            arm_refs,
        }
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Fills `row` (one value per column) from this tick's state. Allocates nothing.
    pub fn fill_row(
        &self,
        schedule: &Schedule,
        cdata: &ControlData,
        sd: &ScheduleData,
        probes: &[f64],
        row: &mut [f64],
    ) {
        for (out, source) in row.iter_mut().zip(&self.sources) {
            *out = match *source {
                Source::Q(i) => cdata.q[i],
                Source::Qd(i) => cdata.qdot[i],
                Source::Tau(i) => cdata.tau[i],
                Source::Tip { arm, axis } => {
                    cdata.frames[schedule.arms[arm].tip_slot]
                        .pose
                        .translation
                        .vector[axis]
                }
                Source::Reference { arm, axis } => self.arm_refs[arm]
                    .filter(|&e| sd.active[e])
                    .and_then(|e| schedule.reference_of(sd, e))
                    .map_or(f64::NAN, |r| r.position[axis]),
                Source::Condition { arm } => {
                    calc_condition_number(&cdata.frames[schedule.arms[arm].tip_slot].jacobian)
                }
                Source::Probe(i) => probes[i],
                Source::Input { input, axis } => sd.input_reading(input, axis),
                Source::InputAge(input) => match sd.inputs.get(input) {
                    Some(s) if s.received => sd.now - s.stamp,
                    _ => f64::NAN,
                },
            };
        }
    }
}

/// Column names of the trace for a schedule, in the order rows are written.
pub fn trace_columns(schedule: &Schedule, model: &Model) -> Vec<String> {
    Columns::new(schedule, model).names
}
