//! `tasks/panda_peg.imp` in the simulator (issue 12): a Franka Panda lowers a held peg onto a
//! plate until its wrist sensor feels the contact, searches with a spiral (two oscillations 90°
//! apart whose amplitude ramps up) until `tip_position(hand).z` shows that the peg dropped into
//! the hole, then pushes it 3 cm in with a soft vertical spring.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use imp::backends::sim_backend::{SimBackend, sim_config};
use imp::pipeline::{LoadOptions, load};
use imp::runtime::run::{RunOptions, run};
use std::path::Path;

#[test]
fn issue_12_panda_peg_finds_the_hole_with_a_spiral_and_inserts() {
    let options = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tasks/panda_peg.imp");
    let loaded = match load(&path, &options) {
        Ok(l) => l,
        Err(d) => panic!("panda_peg.imp does not load: {d:?}"),
    };
    let mut backend = SimBackend::from_model(
        &loaded.model,
        &loaded.urdf_path,
        sim_config(&loaded.schedule, 0, false),
    )
    .expect("simulator");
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
    // On the plate the TCP rests at about z = 0.185 m.
    let on_plate = stats("height", "press");
    assert!(
        (on_plate.mean - 0.185).abs() < 0.003,
        "TCP on the plate at {:.4} m",
        on_plate.mean
    );
    // The search ends because the peg dropped (its condition), well before its timeout.
    let search = phase("search");
    let took = search.end_s - search.start_s;
    println!("search ended by {:?} after {took:.2} s", search.ended_by);
    assert_eq!(
        search.ended_by,
        Some("condition"),
        "the spiral searched {took:.1} s without finding the hole"
    );
    // Then the peg goes 3 cm into the 4 cm plate: the TCP ends about 3 cm below where it rested.
    let inserted = stats("height", "insert");
    let depth = on_plate.mean - inserted.min;
    println!("inserted {:.1} mm", depth * 1000.0);
    assert!(
        (0.025..0.038).contains(&depth),
        "the peg went {:.1} mm into the hole, wanted about 30 mm",
        depth * 1000.0
    );
}
