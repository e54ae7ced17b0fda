//! `tasks/panda_peg.imp` in the simulator (issue 12): a Franka Panda lowers a held peg onto a
//! plate until its wrist sensor feels the contact, searches with a spiral (two oscillations 90°
//! apart whose amplitude ramps up) from 1 cm off the hole's axis until `tip_position(hand).z`
//! shows that the peg dropped into the hole, then pushes it 3 cm in with a soft spring. The
//! peg's depth and place are read from the simulated peg itself.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use sim_task::{load_script, sim_backend};
use std::path::Path;

/// The hole's axis (x, y) and the plate's top (z), m, as the script lays them out.
const HOLE: [f64; 2] = [0.458, -0.006];
const PLATE_TOP: f64 = 0.09;
/// Radial clearance between the peg (10 mm) and the hole (13 mm), and the peg's chamfer (m).
const CLEARANCE: f64 = 0.003;
const CHAMFER: f64 = 0.004;
const PEG_HALF_LENGTH: f64 = 0.04;

#[test]
fn issue_12_panda_peg_finds_the_hole_with_a_spiral_and_inserts() {
    let loaded = load_script(Path::new("tasks/panda_peg.imp"));
    let mut backend = sim_backend(&loaded, 0);
    let opts = RunOptions {
        decimate: 10,
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    assert!(!s.safety.safe_stop, "safe stop: {:?}", s.safety.reason);
    let phase = |name: &str| {
        s.phases
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no phase {name}"))
    };
    let stats = |probe: &str, phase: &str| {
        s.probes
            .get(probe)
            .and_then(|p| p.per_phase.get(phase))
            .unwrap_or_else(|| panic!("no statistics for {probe} in {phase}"))
            .clone()
    };
    // The lowering ends on the sensor's contact, not on its timeout.
    let lower = phase("lower");
    println!(
        "lower ended by {:?} after {:.2} s",
        lower.ended_by,
        lower.end_s - lower.start_s
    );
    assert_eq!(lower.ended_by, Some("condition"), "no contact felt");
    // On the plate the TCP rests at about z = 0.185 m (the peg's tip 9.5 cm below it), pressed
    // by the z spring 15 mm below: about 600 N/m × 15 mm = 9 N, less the peg's 1 N weight.
    let on_plate = stats("height", "press");
    let press = stats("contact", "press");
    println!(
        "on the plate: TCP at {:.4} m, sensor {:.2} N (max {:.2} N)",
        on_plate.mean, press.mean, press.max
    );
    assert!(
        (on_plate.mean - 0.185).abs() < 0.003,
        "TCP on the plate at {:.4} m",
        on_plate.mean
    );
    assert!(press.max > 3.0 && press.max < 15.0, "pressing {press:?}");
    // The search starts off the hole's axis by more than the chamfer can catch: the peg has to
    // be moved to the hole; it cannot just slide in.
    let (x0, y0) = (
        stats("along_x", "press").mean,
        stats("along_y", "press").mean,
    );
    let offset = (x0 - HOLE[0]).hypot(y0 - HOLE[1]);
    println!(
        "the search starts {:.1} mm off the hole's axis",
        offset * 1e3
    );
    assert!(
        offset > CLEARANCE + CHAMFER,
        "the search started only {:.1} mm off the axis",
        offset * 1e3
    );
    // The search ends because the peg dropped (its condition), well before its timeout, and the
    // spiral really moved the hand: its x and y each spanned several millimetres.
    let search = phase("search");
    let took = search.end_s - search.start_s;
    let (sx, sy) = (stats("along_x", "search"), stats("along_y", "search"));
    let sensed = stats("contact", "search");
    println!(
        "search ended by {:?} after {took:.2} s, x {:.4}..{:.4} m, y {:.4}..{:.4} m, sensor \
         max {:.1} N",
        search.ended_by, sx.min, sx.max, sy.min, sy.max, sensed.max
    );
    assert_eq!(
        search.ended_by,
        Some("condition"),
        "the spiral searched {took:.1} s without finding the hole"
    );
    assert!(sx.max - sx.min > 0.004 && sy.max - sy.min > 0.004);
    assert!(
        sensed.max < 60.0,
        "the search hit the plate with {sensed:?}"
    );
    // Then the soft spring pushes the peg 3 cm into the 4 cm plate: the simulated peg's tip is
    // 3 cm below the plate's top, inside the hole (its axis within the clearance of the hole's),
    // and still in the hand.
    let inserted = stats("height", "insert");
    let sensed = stats("contact", "insert");
    let world = backend.world();
    let peg = world.object_id("peg").expect("the peg");
    let at = world.object_pose(peg).expect("its pose").translation.vector;
    let depth = PLATE_TOP - (at.z - PEG_HALF_LENGTH);
    let off_axis = (at.x - HOLE[0]).hypot(at.y - HOLE[1]);
    println!(
        "inserted: peg tip {:.1} mm below the plate's top, {:.2} mm off the hole's axis; TCP \
         {:.1} mm below where it rested; sensor {:.1}..{:.1} N",
        depth * 1e3,
        off_axis * 1e3,
        (on_plate.mean - inserted.min) * 1e3,
        sensed.min,
        sensed.max
    );
    assert!(
        (0.027..0.034).contains(&depth),
        "the peg went {:.1} mm into the hole, wanted about 30 mm",
        depth * 1e3
    );
    assert!(off_axis < CLEARANCE + 3e-4, "peg {off_axis} m off the axis");
    assert!(
        sensed.min > -15.0 && sensed.max < 15.0,
        "inserting: {sensed:?}"
    );
    assert_eq!(
        world.held_objects("panda_hand_tcp").expect("tip"),
        vec![peg]
    );
}
