//! Parallel branches and task-wide guards in the simulator: two branches on different timings
//! (each phase's times in `summary.json`, a phase column per branch in `trace.csv`), a
//! `parallel race` ended by its first branch, a `goto` out of a branch that cuts the other
//! one, and a task-wide guard that fires while branches run.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use imp::runtime::summary::{PhaseSpan, Summary};
use imp::runtime::trace::Trace;
use sim_task::{load_text, sim_backend};

/// Baxter's two arms, each with a soft Cartesian hold, then `task`.
fn script(task: &str) -> String {
    format!(
        "robot baxter = urdf(\"{}\") {{
    arm left = chain(base -> left_gripper)
    arm right = chain(base -> right_gripper)
    rate 1 kHz
    armature left = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2
    armature right = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2
}}
let kx = diag(600 N/m, 600 N/m, 600 N/m, 10 Nm/rad, 10 Nm/rad, 10 Nm/rad)
let bx = diag(40 Ns/m, 40 Ns/m, 40 Ns/m, 0.6 Nms/rad, 0.6 Nms/rad, 0.6 Nms/rad)
element hold_l = cartesian(left) {{ stiffness kx  damping bx  reference start }}
element hold_r = cartesian(right) {{ stiffness kx  damping bx  reference start }}
{task}",
        robots::baxter_urdf().display()
    )
}

/// Runs `task` with a report; the summary and the trace.
fn run_task(name: &str, task: &str) -> (Summary, Trace) {
    let loaded = load_text(&format!("{name}.imp"), script(task), None);
    let mut backend = sim_backend(&loaded, 0);
    let dir = std::env::temp_dir().join(format!("imp-par-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        report_dir: Some(dir.clone()),
        decimate: 10,
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    let tr = Trace::read(&dir.join("trace.csv")).expect("trace");
    std::fs::remove_dir_all(&dir).ok();
    (s, tr)
}

fn span<'a>(s: &'a Summary, name: &str) -> &'a PhaseSpan {
    s.phases
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no phase {name}: {:?}", s.phases))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 2e-3
}

/// The row of the first tick at or after `t`.
fn row(tr: &Trace, t: f64) -> usize {
    tr.t.iter().position(|x| *x >= t - 1e-9).expect("a row")
}

/// Branch `b`'s phase column at row `i`.
fn lane<'a>(tr: &'a Trace, b: &str, i: usize) -> &'a str {
    let (_, col) = tr
        .branches
        .iter()
        .find(|(n, _)| n == b)
        .unwrap_or_else(|| panic!("no column phase.{b}"));
    &col[i]
}

#[test]
fn issue_27_two_branches_run_on_their_own_timings() {
    let (s, tr) = run_task(
        "timings",
        "task two {
    phase settle for 0.5 s { add hold_l, hold_r }
    parallel {
        branch left_side {
            phase up_l for 1 s { move hold_l.reference by [0, 0, 4 cm] over 1 s }
            phase wait_l for 0.5 s { }
        }
        branch right_side { phase up_r for 2 s { move hold_r.reference by [0, 0, 4 cm] over 2 s } }
    }
    phase rest for 0.5 s { }
}",
    );
    assert_eq!(s.outcome.as_ref().map(|o| o.status), Some("succeeded"));
    let names: Vec<(&str, Option<&str>)> = s
        .phases
        .iter()
        .map(|p| (p.name.as_str(), p.branch.as_deref()))
        .collect();
    assert_eq!(
        names,
        [
            ("settle", None),
            ("up_l", Some("left_side")),
            ("up_r", Some("right_side")),
            ("wait_l", Some("left_side")),
            ("rest", None)
        ]
    );
    for (name, start, end) in [
        ("up_l", 0.5, 1.5),
        ("wait_l", 1.5, 2.0),
        ("up_r", 0.5, 2.5),
        ("rest", 2.5, 3.0),
    ] {
        let p = span(&s, name);
        assert!(close(p.start_s, start) && close(p.end_s, end), "{p:?}");
        assert_eq!(p.ended_by, Some("duration"), "{p:?}");
    }
    // The trace: the block's label in `phase`, each branch's phase in its own column.
    let at = |t: f64| {
        let i = row(&tr, t);
        (
            tr.phase[i].as_str(),
            lane(&tr, "left_side", i),
            lane(&tr, "right_side", i),
        )
    };
    assert_eq!(at(0.2), ("settle", "", ""));
    assert_eq!(at(1.0), ("parallel", "up_l", "up_r"));
    assert_eq!(at(1.7), ("parallel", "wait_l", "up_r"));
    assert_eq!(at(2.2), ("parallel", "", "up_r"));
    assert_eq!(at(2.7), ("rest", "", ""));
    // Each hand rose on its own timing: the left one 4 cm by 1.5 s, the right one half way.
    let z = |arm: &str, t: f64| tr.column(&format!("{arm}.z")).unwrap()[row(&tr, t)];
    let (dl, dr) = (
        z("left", 1.5) - z("left", 0.5),
        z("right", 1.5) - z("right", 0.5),
    );
    assert!((dl - 0.04).abs() < 0.006, "left rose {dl:.4} m by 1.5 s");
    assert!((dr - 0.02).abs() < 0.006, "right rose {dr:.4} m by 1.5 s");
    let dr = z("right", 2.5) - z("right", 0.5);
    assert!((dr - 0.04).abs() < 0.006, "right rose {dr:.4} m by 2.5 s");
}

#[test]
fn issue_27_a_race_ends_with_its_first_branch() {
    let (s, tr) = run_task(
        "race",
        "task race {
    phase settle for 0.5 s { add hold_l, hold_r }
    parallel race {
        branch timer { phase wait for 1 s { } }
        branch sway {
            phase swing { oscillate hold_r.reference amplitude 1 cm at 1 Hz along [0, 1, 0] ramp 0.2 s }
        }
    }
    phase later for 0.5 s { }
}",
    );
    assert_eq!(s.outcome.as_ref().map(|o| o.status), Some("succeeded"));
    let (wait, swing, later) = (span(&s, "wait"), span(&s, "swing"), span(&s, "later"));
    assert_eq!(wait.ended_by, Some("duration"));
    // The endless branch is cut when the timer ends, and the task goes on.
    assert_eq!(swing.ended_by, Some("cut"), "{swing:?}");
    assert!(close(swing.end_s, 1.5), "{swing:?}");
    assert!(
        close(later.start_s, 1.5) && close(later.end_s, 2.0),
        "{later:?}"
    );
    let i = row(&tr, 1.0);
    assert_eq!(
        (lane(&tr, "timer", i), lane(&tr, "sway", i)),
        ("wait", "swing")
    );
    // The right hand swayed while the race ran.
    let y = tr.column("right.y").unwrap();
    let (i0, i1) = (row(&tr, 0.5), row(&tr, 1.5));
    let (lo, hi) = y[i0..i1]
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(hi - lo > 0.005, "the right hand swayed {:.4} m", hi - lo);
}

#[test]
fn issue_27_a_goto_out_of_a_branch_cuts_the_other_branch() {
    let (s, _) = run_task(
        "goto",
        "task leave {
    phase settle for 0.5 s { add hold_l, hold_r }
    parallel {
        branch quick { phase q for 0.6 s { } then goto done }
        branch slow { phase s1 for 3 s { move hold_r.reference by [0, 0, 3 cm] over 3 s } }
    }
    phase skipped for 1 s { }
    phase done for 0.4 s { }
}",
    );
    let names: Vec<&str> = s.phases.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["settle", "q", "s1", "done"]);
    let (s1, done) = (span(&s, "s1"), span(&s, "done"));
    assert_eq!(s1.ended_by, Some("cut"));
    assert!(close(s1.end_s, 1.1), "{s1:?}");
    assert!(
        close(done.start_s, 1.1) && close(done.end_s, 1.5),
        "{done:?}"
    );
}

#[test]
fn issue_27_a_task_guard_fires_inside_a_branch() {
    let (s, tr) = run_task(
        "guard",
        "task guarded {
    when elapsed > 1.2 s fail \"too slow\"
    phase settle for 0.5 s { add hold_l, hold_r }
    parallel {
        branch a { phase a1 for 2 s { move hold_l.reference by [0, 0, 3 cm] over 2 s } }
        branch b { phase b1 for 0.3 s { }  phase b2 for 2 s { } }
    }
    phase never for 1 s { }
}",
    );
    let outcome = s.outcome.as_ref().expect("an outcome");
    assert_eq!(outcome.status, "failed");
    assert_eq!(outcome.message.as_deref(), Some("too slow"));
    // Both branches' running phases end at the guard, with its line.
    for name in ["a1", "b2"] {
        let p = span(&s, name);
        assert_eq!(p.ended_by, Some("reaction"), "{p:?}");
        assert_eq!(p.reaction_line, Some(13), "{p:?}");
        assert!(close(p.end_s, 1.2), "{p:?}");
    }
    assert_eq!(span(&s, "b1").ended_by, Some("duration"));
    assert!(s.phases.iter().all(|p| p.name != "never"));
    assert!(tr.t.last().copied().unwrap_or(0.0) < 1.3);
}
