//! Bytes on the wire: our CDR encoding of every bridge message type is byte-identical to Cyclone
//! DDS's encoding of the same sample, and we decode Cyclone's bytes back to the same values.

mod ros2_support;

use imp::backends::ros2::msg::{
    Float64MultiArray, Header, JointCommand, JointState, MultiArrayDimension, MultiArrayLayout,
    Time, from_cdr_bytes, to_cdr_bytes,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::fmt::Debug;
use std::process::Command;

fn cyclone_samples() -> BTreeMap<String, Vec<u8>> {
    let py = ros2_support::python_with_cyclonedds();
    let out = Command::new(py)
        .arg(ros2_support::peer_script("cyclone_peer.py"))
        .arg("samples")
        .output()
        .expect("run the Cyclone peer");
    assert!(
        out.status.success(),
        "cyclone_peer.py samples failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut samples = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("JSON line");
        let name = v["type"].as_str().expect("type").to_string();
        let hex = v["hex"].as_str().expect("hex");
        let bytes = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).expect("hex digit"))
            .collect();
        samples.insert(name, bytes);
    }
    samples
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn check<T: Serialize + DeserializeOwned + PartialEq + Debug>(
    samples: &BTreeMap<String, Vec<u8>>,
    name: &str,
    ours: T,
) {
    let theirs = samples
        .get(name)
        .unwrap_or_else(|| panic!("Cyclone printed no `{name}` sample"));
    let bytes = to_cdr_bytes(&ours).expect("serialize");
    assert_eq!(
        hex(&bytes),
        hex(theirs),
        "{name}: our CDR (left) differs from Cyclone's (right)"
    );
    let decoded: T = from_cdr_bytes(theirs).expect("decode Cyclone's bytes");
    assert_eq!(
        decoded, ours,
        "{name}: Cyclone's bytes decode to another value"
    );
}

#[test]
fn our_cdr_matches_cyclone_byte_for_byte() {
    let samples = cyclone_samples();
    let stamp = Time {
        sec: 1_700_000_123,
        nanosec: 456_789_000,
    };
    let header = Header {
        stamp,
        frame_id: "base".into(),
    };
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    check(&samples, "Time", stamp);
    check(&samples, "Header", header.clone());
    check(
        &samples,
        "JointState",
        JointState {
            header,
            name: names(&["left_s0", "left_s1", "left_e0"]),
            position: vec![0.5, -1.25, 3.0],
            velocity: vec![0.0, 0.125, -2.5],
            effort: vec![1.5, -0.75, 10.0],
        },
    );
    check(
        &samples,
        "JointStateNoEffort",
        JointState {
            header: Header {
                stamp: Time { sec: 0, nanosec: 1 },
                frame_id: String::new(),
            },
            name: names(&["j"]),
            position: vec![1e-9],
            velocity: vec![-7.0],
            effort: vec![],
        },
    );
    check(
        &samples,
        "Float64MultiArray",
        Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "joints".into(),
                    size: 3,
                    stride: 3,
                }],
                data_offset: 0,
            },
            data: vec![1.0, -2.0, 0.1],
        },
    );
    check(
        &samples,
        "Float64MultiArrayEmpty",
        Float64MultiArray::default(),
    );
    check(
        &samples,
        "JointCommand",
        JointCommand {
            mode: JointCommand::TORQUE_MODE,
            command: vec![0.25, -4.0, 12.5],
            names: names(&["right_s0", "right_e1", "right_w2"]),
        },
    );
    assert_eq!(samples.len(), 7, "a Cyclone sample is not checked");
}
