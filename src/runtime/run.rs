//! The tick loop: read state, advance the schedule, compose torques, saturate, write; with a trace, probe statistics, a safe stop on faults and a summary at the end.

use super::backend::Backend;
use super::plots::{self, Figure};
use super::safety::{SafeStop, StopCause, first_non_finite};
use super::summary::{PhaseSpan, ProbeTable, Safety, Summary};
use super::trace::{Trace, TraceWriter};
use crate::check::program::ProbeKind;
use crate::compile::schedule::Schedule;
use crate::control::ElementParams;
use crate::diagnostics::Diagnostic;
use crate::model::{Data, Model, linalg::calc_condition_number};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Where `trace.csv`, `summary.json` and the plots go (none: nothing is written).
    pub report_dir: Option<PathBuf>,
    /// Record every n-th tick in the trace.
    pub decimate: usize,
    /// Pace the loop to the wall clock (the simulator otherwise runs as fast as it can).
    pub realtime: bool,
    /// Stop after this much task time even if phases remain.
    pub max_time: Option<f64>,
    /// Show a progress bar on stderr.
    pub progress: bool,
    pub seed: u64,
    /// Set by Ctrl-C; the loop then stops safely.
    pub interrupt: Arc<AtomicBool>,
    /// Joint damping of the safe-stop hold, N·m·s/rad.
    pub hold_damping: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            report_dir: None,
            decimate: 10,
            realtime: false,
            max_time: None,
            progress: false,
            seed: 0,
            interrupt: Arc::new(AtomicBool::new(false)),
            hold_damping: 5.0,
        }
    }
}

/// Column names of the trace for a schedule, in the order rows are written.
pub fn trace_columns(schedule: &Schedule, model: &Model) -> Vec<String> {
    let mut c = Vec::new();
    for n in model.dof_names() {
        c.push(format!("q.{n}"));
    }
    for n in model.dof_names() {
        c.push(format!("qd.{n}"));
    }
    for n in model.dof_names() {
        c.push(format!("tau.{n}"));
    }
    for a in &schedule.arms {
        for ax in ["x", "y", "z"] {
            c.push(format!("{}.{ax}", a.name));
        }
        for ax in ["x", "y", "z"] {
            c.push(format!("{}.x0.{ax}", a.name));
        }
        c.push(format!("{}.cond", a.name));
    }
    for p in &schedule.probes {
        c.push(format!("probe.{}", p.name.node));
    }
    c
}

/// The first Cartesian element of each arm: its reference is the arm's x0 in the trace.
fn arm_reference_elements(schedule: &Schedule) -> Vec<Option<usize>> {
    schedule
        .arms
        .iter()
        .enumerate()
        .map(|(ai, _)| {
            schedule
                .elements
                .iter()
                .position(|e| e.arm == Some(ai) && matches!(e.initial, ElementParams::Cartesian(_)))
        })
        .collect()
}

/// What went wrong at which script line: the first active element whose own torques are not
/// finite (each is evaluated alone on a copy of the tick's data; this runs only on a fault),
/// else the phase being run.
fn blame(schedule: &Schedule, cdata: &crate::control::ControlData, phase: usize) -> String {
    for (i, e) in schedule.elements.iter().enumerate() {
        if !cdata.active[i] {
            continue;
        }
        let mut alone = cdata.clone();
        alone
            .active
            .iter_mut()
            .enumerate()
            .for_each(|(j, a)| *a = j == i);
        let bad = match schedule.controller(phase).calc_torques(&mut alone) {
            Ok(_) => first_non_finite(alone.tau.as_slice()).is_some(),
            Err(_) => true,
        };
        if bad {
            return format!("element `{}` ({})", e.name, schedule.locate(e.span));
        }
    }
    match schedule.phases.get(phase) {
        Some(p) => format!(
            "the torques composed in phase `{}` ({})",
            p.name,
            schedule.locate(p.span)
        ),
        None => "the composed torques".to_string(),
    }
}

/// Runs `schedule` on `backend` until the last phase ends, a fault, or Ctrl-C. The trace and
/// summary are written as the run goes, so a stop loses nothing already recorded.
pub fn run(
    schedule: &Schedule,
    model: &Model,
    backend: &mut dyn Backend,
    opts: &RunOptions,
) -> Result<Summary, Diagnostic> {
    let src = schedule.source.clone();
    let io_err = |what: &str, e: std::io::Error| {
        Diagnostic::error("imp::report-io", format!("cannot write {what}: {e}"))
            .with_help("check that the report folder is writable")
    };
    let joints: Vec<String> = model.dof_names().to_vec();
    backend.bind(&joints, schedule)?;
    let n = model.num_dofs();
    let mut mdata = Data::new(model);
    let (mut sd, mut cdata) = schedule.make_data()?;
    let columns = trace_columns(schedule, model);
    let mut row = vec![0.0; columns.len()];
    let mut probes = vec![f64::NAN; schedule.probes.len()];
    let mut table = ProbeTable::new(schedule.probes.len(), schedule.phases.len().max(1));
    let arm_refs = arm_reference_elements(schedule);
    let mut trace = match &opts.report_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| io_err("the report folder", e))?;
            Some(
                TraceWriter::create(&dir.join("trace.csv"), &columns, 200)
                    .map_err(|e| io_err("trace.csv", e))?,
            )
        }
        None => None,
    };
    let mut safe = SafeStop::new(n, opts.hold_damping, 0.2, 0.5);
    let mut stop: Option<StopCause> = None;
    let mut saturation_events: u64 = 0;
    let mut phases: Vec<PhaseSpan> = Vec::with_capacity(schedule.phases.len());
    let dt = schedule.dt();
    let wall0 = Instant::now();
    let total_hint: f64 = schedule
        .phases
        .iter()
        .map(|p| p.duration.or(p.timeout).unwrap_or(10.0))
        .sum();
    let bar = opts.progress.then(|| {
        let b = indicatif::ProgressBar::new((total_hint.max(dt) * 1000.0) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} ms  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut ticks: u64 = 0;
    let mut t;
    let mut started = false;
    loop {
        t = backend.time();
        // 1. State.
        if let Err(f) = backend.read_state(cdata.q.as_mut_slice(), cdata.qdot.as_mut_slice()) {
            stop.get_or_insert(StopCause::Backend {
                message: f.to_string(),
            });
            safe.trigger(t);
            break;
        }
        if let Some(i) =
            first_non_finite(cdata.q.as_slice()).or_else(|| first_non_finite(cdata.qdot.as_slice()))
        {
            stop.get_or_insert(StopCause::NonFinite {
                what: format!("the measured state of joint `{}`", joints[i]),
            });
            safe.trigger(t);
        }
        // 2. Kinematics, probes and the schedule.
        if !safe.is_active() {
            if let Err(e) = schedule.binding.calc_frames(model, &mut mdata, &mut cdata) {
                stop.get_or_insert(StopCause::Backend {
                    message: format!("kinematics: {e}"),
                });
                safe.trigger(t);
            }
            backend.calc_probes(schedule, &mut probes);
            calc_runtime_probes(schedule, &sd, &cdata, &mut probes);
            if !started {
                schedule.calc_start(&mut sd, &mut cdata, t);
                started = true;
                if let Some(p) = schedule.phases.first() {
                    phases.push(PhaseSpan {
                        name: p.name.clone(),
                        start_s: t,
                        end_s: t,
                    });
                    if let Some(b) = &bar {
                        b.set_message(p.name.clone());
                    }
                }
            } else {
                let signals = crate::runtime::sequencer::Signals { probes: &probes };
                if let Some(k) = schedule.calc_advance(&mut sd, &mut cdata, &signals, t) {
                    if let Some(last) = phases.last_mut() {
                        last.end_s = t;
                    }
                    phases.push(PhaseSpan {
                        name: schedule.phases[k].name.clone(),
                        start_s: t,
                        end_s: t,
                    });
                    if let Some(b) = &bar {
                        b.set_message(schedule.phases[k].name.clone());
                    }
                }
                if sd.finished {
                    break;
                }
            }
            for ev in sd.due.iter() {
                if let Err(f) = backend.apply(schedule, ev) {
                    stop.get_or_insert(StopCause::Backend {
                        message: f.to_string(),
                    });
                    safe.trigger(t);
                }
            }
        }
        if opts.interrupt.load(Ordering::Relaxed) && !safe.is_active() {
            stop.get_or_insert(StopCause::Interrupted);
            safe.trigger(t);
        }
        // 3-4. Composed, saturated torques (or the safe stop's).
        if !safe.is_active() {
            cdata.active.copy_from_slice(&sd.active);
            // The controller reports non-finite inputs or outputs as an error (and zeroes its
            // output); either way the fault is pinned on the element that produced it.
            let fault = match schedule.controller(sd.phase).calc_torques(&mut cdata) {
                Ok(rep) => {
                    saturation_events += u64::from(rep.num_clamped);
                    first_non_finite(cdata.tau.as_slice())
                        .map(|_| String::from("a non-finite torque"))
                }
                Err(e) => Some(e.to_string()),
            };
            match fault {
                Some(detail) => {
                    stop.get_or_insert(StopCause::NonFinite {
                        what: format!("{} ({detail})", blame(schedule, &cdata, sd.phase)),
                    });
                    safe.trigger(t);
                }
                None => safe.record_good(cdata.tau.as_slice()),
            }
        }
        if safe.is_active() {
            safe.calc_torque(t, cdata.qdot.as_slice(), cdata.tau.as_mut_slice());
        }
        // 5. Write.
        if let Err(f) = backend.write_torques(cdata.tau.as_slice()) {
            stop.get_or_insert(StopCause::Backend {
                message: f.to_string(),
            });
            if !safe.is_active() {
                safe.trigger(t);
            } else {
                break;
            }
        }
        // Record.
        let phase_idx = sd.phase.min(schedule.phases.len().saturating_sub(1));
        for (pi, v) in probes.iter().enumerate() {
            table.push(pi, phase_idx, *v);
        }
        if ticks.is_multiple_of(opts.decimate.max(1) as u64)
            && let Some(tr) = trace.as_mut()
        {
            fill_row(schedule, model, &cdata, &sd, &arm_refs, &probes, &mut row);
            let phase_name = if safe.is_active() {
                "safe-stop"
            } else {
                schedule
                    .phases
                    .get(phase_idx)
                    .map_or("", |p| p.name.as_str())
            };
            if let Err(e) = tr.write_row(t, phase_name, &row) {
                return Err(io_err("trace.csv", e).with_source(src));
            }
        }
        ticks += 1;
        if let Some(b) = &bar
            && ticks.is_multiple_of(100)
        {
            b.set_position((t * 1000.0) as u64);
        }
        if safe.finished(t) {
            break;
        }
        if let Some(max) = opts.max_time
            && t >= max
            && !safe.is_active()
        {
            break;
        }
        if let Err(f) = backend.advance() {
            stop.get_or_insert(StopCause::Backend {
                message: f.to_string(),
            });
            break;
        }
        if opts.realtime {
            let ahead = backend.time() - wall0.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
            }
        }
    }
    if let Some(last) = phases.last_mut() {
        last.end_s = t;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(tr) = trace.as_mut() {
        tr.flush().map_err(|e| io_err("trace.csv", e))?;
    }
    drop(trace);
    let phase_names: Vec<String> = schedule.phases.iter().map(|p| p.name.clone()).collect();
    let probe_names: Vec<String> = schedule
        .probes
        .iter()
        .map(|p| p.name.node.clone())
        .collect();
    let summary = Summary {
        script: src.name.clone(),
        backend: backend.name().to_string(),
        seed: opts.seed,
        sim_time_s: t,
        wall_time_s: wall0.elapsed().as_secs_f64(),
        ticks,
        rate_hz: schedule.rate_hz,
        phases,
        probes: table.to_summary(&probe_names, &phase_names),
        safety: Safety {
            saturation_events,
            safe_stop: stop.is_some(),
            reason: stop.as_ref().map(StopCause::describe),
        },
        bridge: backend.bridge_stats(),
    };
    if let Some(dir) = &opts.report_dir {
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| io_err("summary.json", std::io::Error::other(e)))?;
        std::fs::write(dir.join("summary.json"), json).map_err(|e| io_err("summary.json", e))?;
        write_plots(schedule, model, dir, &summary)
            .map_err(|e| Diagnostic::error("imp::report-plot", e))?;
    }
    Ok(summary)
}

/// Probes the runtime computes itself from the model: strokes and commanded torques.
fn calc_runtime_probes(
    schedule: &Schedule,
    sd: &crate::runtime::sequencer::ScheduleData,
    cdata: &crate::control::ControlData,
    out: &mut [f64],
) {
    for (i, p) in schedule.probes.iter().enumerate() {
        match &p.kind {
            ProbeKind::Stroke { arm } => {
                let Some(a) = schedule.arms.get(arm.0) else {
                    continue;
                };
                let pos = cdata.frames[a.tip_slot].pose.translation.vector;
                // Along the direction of the arm's current oscillation, about where it started.
                out[i] = schedule
                    .elements
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.arm == Some(arm.0))
                    .find_map(|(e, _)| schedule.oscillation_of(sd, e))
                    .map_or(f64::NAN, |(dir, origin)| (pos - origin).dot(&dir));
            }
            ProbeKind::TipPosition { arm } => {
                out[i] = schedule.arms.get(arm.0).map_or(f64::NAN, |a| {
                    cdata.frames[a.tip_slot].pose.translation.vector.norm()
                });
            }
            ProbeKind::JointTorque { arm } => {
                out[i] = schedule.arms.get(arm.0).map_or(f64::NAN, |a| {
                    a.chain
                        .dofs()
                        .iter()
                        .map(|&d| cdata.tau[d] * cdata.tau[d])
                        .sum::<f64>()
                        .sqrt()
                });
            }
            _ => {}
        }
    }
}

fn fill_row(
    schedule: &Schedule,
    model: &Model,
    cdata: &crate::control::ControlData,
    sd: &crate::runtime::sequencer::ScheduleData,
    arm_refs: &[Option<usize>],
    probes: &[f64],
    row: &mut [f64],
) {
    let n = model.num_dofs();
    row[..n].copy_from_slice(cdata.q.as_slice());
    row[n..2 * n].copy_from_slice(cdata.qdot.as_slice());
    row[2 * n..3 * n].copy_from_slice(cdata.tau.as_slice());
    let mut k = 3 * n;
    for (ai, a) in schedule.arms.iter().enumerate() {
        let fs = &cdata.frames[a.tip_slot];
        let x = fs.pose.translation.vector;
        row[k..k + 3].copy_from_slice(x.as_slice());
        let x0 = arm_refs[ai]
            .filter(|&e| sd.active[e])
            .and_then(|e| schedule.reference_of(sd, e))
            .map_or(nalgebra::Vector3::repeat(f64::NAN), |r| r.position);
        row[k + 3..k + 6].copy_from_slice(x0.as_slice());
        row[k + 6] = calc_condition_number(&fs.jacobian);
        k += 7;
    }
    row[k..k + probes.len()].copy_from_slice(probes);
}

/// x0 against x per axis, probes, torques and condition numbers, phases shaded.
fn write_plots(
    schedule: &Schedule,
    model: &Model,
    dir: &std::path::Path,
    summary: &Summary,
) -> Result<(), String> {
    let trace = Trace::read(&dir.join("trace.csv"))
        .map_err(|e| format!("cannot read the trace back: {e}"))?;
    if trace.t.is_empty() {
        return Ok(());
    }
    for a in &schedule.arms {
        for ax in ["x", "y", "z"] {
            let fig = Figure {
                title: &format!("{} {ax}: reference x0 and position x", a.name),
                y_label: "m",
                columns: vec![format!("{}.x0.{ax}", a.name), format!("{}.{ax}", a.name)],
                log_y: false,
            };
            plots::draw(
                &dir.join(format!("{}_{ax}.svg", a.name)),
                &trace,
                &summary.phases,
                &fig,
            )?;
        }
        let fig = Figure {
            title: &format!("{}: joint torques", a.name),
            y_label: "N·m",
            columns: a
                .chain
                .dof_names(model)
                .iter()
                .map(|n| format!("tau.{n}"))
                .collect(),
            log_y: false,
        };
        plots::draw(
            &dir.join(format!("{}_torques.svg", a.name)),
            &trace,
            &summary.phases,
            &fig,
        )?;
    }
    let cond = Figure {
        title: "Jacobian condition number",
        y_label: "cond(J)",
        columns: schedule
            .arms
            .iter()
            .map(|a| format!("{}.cond", a.name))
            .collect(),
        log_y: true,
    };
    plots::draw(&dir.join("condition.svg"), &trace, &summary.phases, &cond)?;
    if !schedule.probes.is_empty() {
        let fig = Figure {
            title: "probes",
            y_label: "SI units",
            columns: schedule
                .probes
                .iter()
                .map(|p| format!("probe.{}", p.name.node))
                .collect(),
            log_y: false,
        };
        // Probes a backend cannot measure are all NaN; a figure without data is skipped.
        let _ = plots::draw(&dir.join("probes.svg"), &trace, &summary.phases, &fig);
    }
    Ok(())
}
