//! Recording the tick loop: probe statistics, trace rows and `--record` / `--live` samples
//! each tick (step 6), and the plots written after the run.

use super::{Loop, Stop, io_err};
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::runtime::backend::Backend;
use crate::runtime::plots::{self, Figure};
use crate::runtime::record::{PhaseCode, fill_state};
use crate::runtime::sequencer::ScheduleData;
use crate::runtime::summary::Summary;
use crate::runtime::trace::Trace;

impl<'a> Loop<'a> {
    /// Step 6: probe statistics, every n-th tick a trace row and a recorded sample, and the
    /// progress bar.
    pub(super) fn record(&mut self, backend: &mut dyn Backend, t: f64) -> Result<(), Diagnostic> {
        let phase_idx = self.phase_idx();
        self.push_stats();
        self.write_row(t, false)?;
        self.record_sample(backend, t, phase_idx, false);
        self.ticks += 1;
        if let Some(b) = &self.bar
            && self.ticks.is_multiple_of(100)
        {
            b.set_position((t * 1000.0) as u64);
        }
        Ok(())
    }

    /// Notes the phases running now, which this tick's probe readings belong to.
    pub(super) fn note_measured(&mut self) {
        self.measured.clear();
        if self.sd.block.is_some() {
            let running = self.sd.lanes.iter().filter(|l| l.running);
            self.measured.extend(running.map(|l| l.phase));
        } else {
            self.measured.push(self.phase_idx());
        }
    }

    /// Adds the tick's probe readings to the statistics of the phases they were read in.
    pub(super) fn push_stats(&mut self) {
        for &phase in &self.measured {
            for (pi, v) in self.probes.iter().enumerate() {
                self.table.push(pi, phase, *v);
            }
        }
    }

    /// The tick's trace row, every n-th tick or when `last`.
    pub(super) fn write_row(&mut self, t: f64, last: bool) -> Result<(), Diagnostic> {
        let schedule = self.schedule;
        let due = self.ticks.is_multiple_of(self.opts.decimate.max(1) as u64);
        let phase_idx = match last {
            true => self.measured.first().copied().unwrap_or(0),
            false => self.phase_idx(),
        };
        let Some(tr) = self.trace.as_mut().filter(|_| due || last) else {
            return Ok(());
        };
        self.columns
            .fill_row(schedule, &self.cdata, &self.sd, &self.probes, &mut self.row);
        let phase_name = phase_label(schedule, &self.sd, &self.stop, phase_idx);
        let lanes = self
            .sd
            .lanes
            .iter()
            .map(|l| match schedule.phases.get(l.phase) {
                Some(p) if l.running => p.label.as_str(),
                _ => "",
            });
        tr.write_row_branches(t, phase_name, lanes, &self.row)
            .map_err(|e| io_err("trace.csv", e).with_source(schedule.source.clone()))
    }

    /// The trace's phase column for phase `phase_idx`.
    pub(super) fn phase_label(&self, phase_idx: usize) -> &'a str {
        phase_label(self.schedule, &self.sd, &self.stop, phase_idx)
    }

    /// The `--record` and `--live` samples of this tick, when it is one to send. Allocates
    /// nothing.
    pub(super) fn record_sample(
        &mut self,
        backend: &mut dyn Backend,
        t: f64,
        phase_idx: usize,
        last: bool,
    ) {
        if self.recorder.is_none() && self.live.is_none() {
            return;
        }
        let figures = backend.bridge_figures();
        let cause = if self.cause_noted {
            None
        } else {
            self.stop.cause.as_ref()
        };
        for rec in [self.recorder.as_mut(), self.live.as_mut()]
            .into_iter()
            .flatten()
        {
            rec.watch_bridge(t, figures, false);
            if let Some(c) = cause {
                rec.event(t, format!("stop: {}", c.describe()));
            }
        }
        if cause.is_some() {
            self.cause_noted = true;
        }
        let phase = if self.stop.safe.is_active() {
            PhaseCode::SafeStop
        } else if self.phases.is_empty() {
            PhaseCode::None
        } else if self.sd.block.is_some() {
            PhaseCode::Branches(self.generation)
        } else {
            PhaseCode::Phase(phase_idx)
        };
        let (schedule, cdata, sd, probes) = (self.schedule, &self.cdata, &self.sd, &self.probes);
        for rec in [self.recorder.as_mut(), self.live.as_mut()]
            .into_iter()
            .flatten()
        {
            if !last && !rec.wants(self.ticks, phase) {
                continue;
            }
            rec.push(phase, |s, layout| {
                fill_state(s, layout, t, schedule, cdata, sd, probes);
                for (arm, out) in s.wrenches.iter_mut().enumerate() {
                    let mut w = [0.0; 6];
                    *out = matches!(backend.read_tip_wrench(arm, &mut w), Ok(true)).then_some(w);
                }
            });
        }
    }
}

/// The trace's phase column: `safe-stop`, else the label of the parallel block running, else
/// the label of phase `phase_idx`.
pub(super) fn phase_label<'a>(
    schedule: &'a Schedule,
    sd: &ScheduleData,
    stop: &Stop,
    phase_idx: usize,
) -> &'a str {
    if stop.safe.is_active() {
        "safe-stop"
    } else if let Some(b) = sd.block.and_then(|b| schedule.blocks.get(b)) {
        b.label.as_str()
    } else {
        schedule
            .phases
            .get(phase_idx)
            .map_or("", |p| p.label.as_str())
    }
}

/// x0 against x per axis, probes, torques and condition numbers, phases shaded.
pub(super) fn write_plots(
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
