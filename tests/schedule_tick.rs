//! The schedule's per-tick work (phase transitions, gain ramps, moves, oscillations, followed
//! references) plus kinematics and the composed controller, checked for behaviour and for zero
//! heap allocation per tick.

#[path = "support/robots.rs"]
mod robots;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use imp::compile::schedule::Schedule;
use imp::control::{ControlData, ElementParams};
use imp::model::{Data, Model};
use imp::pipeline::{self, LoadOptions};
use imp::runtime::sequencer::{ScheduleData, Signals};

const SCRIPT: &str = r#"
robot baxter = urdf("package://baxter_description/urdf/baxter.urdf", "package://hpp-baxter/urdf/baxter.urdf") {
    arm left  = chain(base -> left_gripper)
    arm right = chain(base -> right_gripper)
    rate 1 kHz
}
let k = diag(500 N/m, 300 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
let b = diag(10 Ns/m, 10 Ns/m, 10 Ns/m, 0.3 Nms/rad, 0.5 Nms/rad, 0.8 Nms/rad)
element hold_l = cartesian(left)  { stiffness k  damping b  relative reference  reference start }
element hold_r = cartesian(right) { stiffness k  damping b  relative reference  reference start }
element tension_l = cartesian(left) { stiffness diag(40 N/m, 40 N/m, 40 N/m, 0 Nm/rad, 0 Nm/rad, 0 Nm/rad)
                                       damping diag(0 Ns/m, 0 Ns/m, 0 Ns/m, 0 Nms/rad, 0 Nms/rad, 0 Nms/rad)
                                       reference hold_l.reference + [0, 10 cm, 0] }
element posture_l = joint(left) { stiffness [0.5, 10, 5, 0.7, 0.7, 0.08, 0.05] Nm/rad
                                  damping [1, 4, 2, 1, 0.5, 0.6, 0.5] Nms/rad  reference start }
element bar = spring(left, right) { stiffness 40 N/m  damping 2 Ns/m  rest_length 30 cm }
task t {
    phase one for 0.5 s {
        add hold_l, hold_r, posture_l, bar
        move hold_l.reference by [0, 0, -5 cm] over 0.4 s min_jerk
    }
    phase two for 0.5 s {
        add tension_l
        retune hold_l { stiffness diag(200 N/m, 250 N/m, 250 N/m, 5 Nm/rad, 8 Nm/rad, 5 Nm/rad) } over 0.3 s
        oscillate hold_l.reference amplitude 7 cm at 1.25 Hz angle 85 deg from y in plane zy ramp 0.2 s
    }
}
"#;

fn load() -> (Schedule, Model) {
    load_text(SCRIPT)
}

fn load_text(script: &str) -> (Schedule, Model) {
    let options = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    let loaded = pipeline::load_source("tick.imp", script.to_string(), None, &options)
        .unwrap_or_else(|diags| {
            let text: Vec<String> = diags.iter().map(|d| d.render(100)).collect();
            panic!("{}", text.join("\n"))
        });
    (loaded.schedule, loaded.model)
}

/// Fresh schedule and model data with both arms at Table 4.2's nominal angles, frames computed.
fn nominal(s: &Schedule, model: &Model) -> (ScheduleData, ControlData, Data) {
    let (sd, mut cdata) = s.make_data().unwrap();
    let mut mdata = Data::new(model);
    // A plausible arm pose: Table 4.2's nominal angles on both arms.
    let q_l = [-0.0820, 0.2963, -1.3254, 1.7641, 0.4177, -1.1360, -1.7603];
    let q_r = [0.0820, 0.2963, 1.3254, 1.7641, -0.4177, -1.1360, 1.7603];
    for (i, j) in ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
        .iter()
        .enumerate()
    {
        cdata.q[model.dof_index(&format!("left_{j}")).unwrap()] = q_l[i];
        cdata.q[model.dof_index(&format!("right_{j}")).unwrap()] = q_r[i];
    }
    s.binding
        .calc_frames(model, &mut mdata, &mut cdata)
        .unwrap();
    (sd, cdata, mdata)
}

#[test]
fn schedule_ticks_move_retune_follow_and_allocate_nothing() {
    let (s, model) = load();
    let (mut sd, mut cdata, mut mdata) = nominal(&s, &model);
    s.calc_start(&mut sd, &mut cdata, 0.0);
    let hold_l = s.elements.iter().position(|e| e.name == "hold_l").unwrap();
    let tension_l = s
        .elements
        .iter()
        .position(|e| e.name == "tension_l")
        .unwrap();
    let x_start = s.reference_of(&sd, hold_l).unwrap().position;
    assert!(
        !sd.active[tension_l],
        "tension_l is added only in phase two"
    );
    let probes: Vec<f64> = vec![];
    let tick = |t: f64, sd: &mut ScheduleData, cdata: &mut ControlData, mdata: &mut Data| {
        let signals = Signals {
            probes: &probes,
            tip_wrenches: &[],
        };
        let started = s.calc_advance(sd, cdata, &signals, t);
        s.binding.calc_frames(&model, mdata, cdata).unwrap();
        cdata.active.copy_from_slice(&sd.active);
        s.controller(sd.phase).calc_torques(cdata).unwrap();
        started
    };
    // Phase one: the move ends 5 cm lower.
    for i in 1..=450 {
        tick(i as f64 * 1e-3, &mut sd, &mut cdata, &mut mdata);
    }
    let x_moved = s.reference_of(&sd, hold_l).unwrap().position;
    assert!(((x_moved - x_start) - nalgebra::Vector3::new(0.0, 0.0, -0.05)).norm() < 1e-9);
    // Phase two starts at 0.5 s: tension follows hold_l + 10 cm in y, gains ramp.
    let mut started = None;
    for i in 451..=850 {
        started = started.or(tick(i as f64 * 1e-3, &mut sd, &mut cdata, &mut mdata));
    }
    assert_eq!(started, Some(1));
    assert!(sd.active[tension_l]);
    let r_hold = s.reference_of(&sd, hold_l).unwrap().position;
    let r_tension = s.reference_of(&sd, tension_l).unwrap().position;
    assert!(
        ((r_tension - r_hold) - nalgebra::Vector3::new(0.0, 0.1, 0.0)).norm() < 1e-12,
        "tension follows hold_l"
    );
    assert!(
        (r_hold - x_moved).norm() > 1e-3,
        "the oscillation moves the reference"
    );
    let ElementParams::Cartesian(c) = &cdata.params[hold_l] else {
        panic!()
    };
    assert!(
        (c.stiffness[(0, 0)] - 200.0).abs() < 1e-9,
        "retune done after 0.3 s: {}",
        c.stiffness[(0, 0)]
    );
    assert!(cdata.tau.iter().all(|v| v.is_finite()));
    // No allocation per tick.
    let n = counting_alloc::count_allocs(|| {
        for i in 851..=990 {
            tick(i as f64 * 1e-3, &mut sd, &mut cdata, &mut mdata);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 140 ticks");
    assert!(sd.finished || sd.phase == 1);
}

/// Branches that start, move on, end and race, under a task-wide guard.
const PARALLEL: &str = r#"
robot baxter = urdf("package://baxter_description/urdf/baxter.urdf", "package://hpp-baxter/urdf/baxter.urdf") {
    arm left  = chain(base -> left_gripper)
    arm right = chain(base -> right_gripper)
    rate 1 kHz
}
let k = diag(500 N/m, 300 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
let b = diag(10 Ns/m, 10 Ns/m, 10 Ns/m, 0.3 Nms/rad, 0.5 Nms/rad, 0.8 Nms/rad)
element hold_l = cartesian(left)  { stiffness k  damping b  reference start }
element hold_r = cartesian(right) { stiffness k  damping b  reference start }
task t {
    when elapsed > 5 s fail "late"
    phase one for 0.1 s { add hold_l, hold_r }
    parallel {
        branch l {
            phase l1 for 0.1 s { move hold_l.reference by [0, 0, 2 cm] over 0.1 s }
            phase l2 for 0.1 s { oscillate hold_l.reference amplitude 1 cm at 2 Hz along [0, 1, 0] ramp 0.05 s }
        }
        branch r { phase r1 for 0.3 s { move hold_r.reference by [0, 0, 2 cm] over 0.3 s } }
    }
    parallel race {
        branch a { phase a1 for 0.1 s { } }
        branch c { phase c1 { retune hold_r { stiffness k } over 0.2 s } }
    }
    phase last for 0.1 s { }
}
"#;

#[test]
fn schedule_ticks_through_parallel_branches_allocate_nothing() {
    let (s, model) = load_text(PARALLEL);
    let (mut sd, mut cdata, mut mdata) = nominal(&s, &model);
    s.calc_start(&mut sd, &mut cdata, 0.0);
    let probes: Vec<f64> = vec![];
    let mut starts = Vec::with_capacity(64);
    let mut run = |from: usize, to: usize, starts: &mut Vec<usize>| {
        for i in from..=to {
            let signals = Signals {
                probes: &probes,
                tip_wrenches: &[],
            };
            s.calc_advance(&mut sd, &mut cdata, &signals, i as f64 * 1e-3);
            starts.extend_from_slice(&sd.started);
            s.binding
                .calc_frames(&model, &mut mdata, &mut cdata)
                .unwrap();
            cdata.active.copy_from_slice(&sd.active);
            s.controller(sd.phase).calc_torques(&mut cdata).unwrap();
        }
        sd.finished
    };
    // Warm up one tick, then count through both blocks and the end of the task.
    run(1, 1, &mut starts);
    let n = counting_alloc::count_allocs(|| {
        assert!(run(2, 700, &mut starts), "the task ends");
    });
    assert_eq!(n, 0, "{n} allocations through the parallel blocks");
    let names: Vec<&str> = starts.iter().map(|&k| s.phases[k].name.as_str()).collect();
    assert_eq!(names, ["l1", "r1", "l2", "a1", "c1", "last"]);
    assert_eq!(
        sd.outcome,
        Some(imp::runtime::sequencer::TaskOutcome::Succeeded)
    );
}

#[test]
fn counting_allocator_sees_allocations() {
    let n = counting_alloc::count_allocs(|| {
        let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
        std::hint::black_box(&v);
    });
    assert!(n >= 1, "the counter must see a Vec allocation");
}
