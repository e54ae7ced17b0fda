//! The recording's writer thread: one channel per topic with its `ros2msg` schema, the link
//! frames from the model's forward kinematics, and each sample's messages CDR-encoded into one
//! reused buffer and handed to an [`Out`]: the MCAP file ([`McapOut`], written in chunks) or the
//! live server (`runtime::live`).

use super::layout::{Layout, TfEdge};
use super::schema::{self, MsgDef};
use super::{Note, PhaseCode, Sample, WriterReport};
use crate::backends::ros2::msg::{
    Float64, Header, JointState, Quaternion, StringMsg, TFMessage, Time, Transform,
    TransformStamped, Vector3, Wrench, WrenchStamped, write_cdr,
};
use crate::model::{Data, Model, calc_forward_kinematics};
use crate::runtime::backend::BRIDGE_FIGURES;
use nalgebra::UnitQuaternion;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::time::Duration;

/// How long the writer sleeps when the queue is empty: at 1 kHz a few samples at a time, far
/// below the pool's 1024.
const POLL: Duration = Duration::from_millis(2);

/// Target uncompressed chunk size: what a full disk can cost at most.
const CHUNK_SIZE: u64 = 256 * 1024;

/// rosbag2's QoS profile of a channel, latched (`transient_local`) or not, so that
/// `ros2 bag play` republishes `/robot_description` and `/tf_static` to late subscribers.
fn qos(latched: bool) -> BTreeMap<String, String> {
    let durability = if latched { 1 } else { 2 };
    let forever = "\n    sec: 2147483647\n    nsec: 4294967295";
    let yaml = format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  deadline:{forever}\n  lifespan:{forever}\n  liveliness: 1\n  liveliness_lease_duration:{forever}\n  avoid_ros_namespace_conventions: false"
    );
    BTreeMap::from([("offered_qos_profiles".to_string(), yaml)])
}

/// Where the encoded messages go: an MCAP file or the live server.
pub trait Out {
    /// Declares a topic of type `def`; `latched` topics (`/tf_static`, `/robot_description`)
    /// are the ones a late subscriber needs. Returns the channel's id for [`Out::write`].
    fn add_channel(
        &mut self,
        def: &'static MsgDef,
        topic: &str,
        latched: bool,
    ) -> Result<u16, String>;
    /// One CDR-encoded message on channel `ch` at `t_ns` (simulation time).
    fn write(&mut self, ch: u16, seq: u32, t_ns: u64, data: &[u8]) -> Result<(), String>;
    /// After the last message.
    fn finish(&mut self) -> Result<(), String>;
}

/// The MCAP file: chunks of uncompressed messages, one schema per message type.
pub struct McapOut {
    out: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<&'static str, u16>,
}

impl McapOut {
    pub fn new(file: File) -> Result<McapOut, String> {
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("imp ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .chunk_size(Some(CHUNK_SIZE));
        let out = options
            .create(BufWriter::new(file))
            .map_err(|e| e.to_string())?;
        Ok(McapOut {
            out,
            schemas: BTreeMap::new(),
        })
    }
}

impl Out for McapOut {
    fn add_channel(
        &mut self,
        def: &'static MsgDef,
        topic: &str,
        latched: bool,
    ) -> Result<u16, String> {
        let schema = match self.schemas.get(def.name) {
            Some(&id) => id,
            None => {
                let id = self
                    .out
                    .add_schema(&def.schema_name(), "ros2msg", def.full_text().as_bytes())
                    .map_err(|e| e.to_string())?;
                self.schemas.insert(def.name, id);
                id
            }
        };
        self.out
            .add_channel(schema, topic, "cdr", &qos(latched))
            .map_err(|e| e.to_string())
    }

    fn write(&mut self, ch: u16, seq: u32, t_ns: u64, data: &[u8]) -> Result<(), String> {
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: seq,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.out
            .write_to_known_channel(&header, data)
            .map_err(|e| describe(&e))
    }

    fn finish(&mut self) -> Result<(), String> {
        self.out.finish().map(drop).map_err(|e| describe(&e))
    }
}

/// A channel and its sequence counter.
struct Channel {
    id: u16,
    seq: u32,
}

/// The writer: the output, its channels, and one persistent message per topic that each
/// sample overwrites in place.
pub(super) struct Writer<O: Out> {
    out: O,
    layout: Arc<Layout>,
    model: Model,
    data: Data,
    urdf: Option<Arc<str>>,
    buf: Vec<u8>,
    messages: u64,
    error: Option<String>,
    last_phase: Option<PhaseCode>,
    joint_states: (Channel, JointState),
    torque: (Channel, JointState),
    tf: (Channel, TFMessage),
    tf_static: Channel,
    description: Channel,
    /// One single-transform message per reference frame, on `/tf`.
    refs: Vec<TFMessage>,
    probes: Vec<Channel>,
    /// `/imp/input/...`, one per [`Layout::inputs`].
    inputs: Vec<Channel>,
    wrenches: Vec<(Channel, WrenchStamped)>,
    phase: (Channel, StringMsg),
    /// `/imp/captures`, when the task has captures: one JSON text per capture taken.
    captures: Option<(Channel, StringMsg)>,
    /// `/imp/bridge/NAME` per bridge figure, once the first figures came.
    bridge: Option<Vec<Channel>>,
    /// `/imp/bridge/events`, once the first event came.
    events: Option<Channel>,
}

fn add_channel<O: Out>(
    out: &mut O,
    def: &'static MsgDef,
    topic: &str,
    latched: bool,
) -> Result<Channel, String> {
    let id = out.add_channel(def, topic, latched)?;
    Ok(Channel { id, seq: 0 })
}

fn joint_state(names: &[String]) -> JointState {
    JointState {
        name: names.to_vec(),
        ..JointState::default()
    }
}

fn transform(parent: &str, child: &str) -> TransformStamped {
    TransformStamped {
        header: Header {
            stamp: Time::default(),
            frame_id: parent.to_string(),
        },
        child_frame_id: child.to_string(),
        transform: Transform::default(),
    }
}

impl<O: Out> Writer<O> {
    pub(super) fn new(
        mut out: O,
        layout: Arc<Layout>,
        model: Model,
        urdf: Option<Arc<str>>,
    ) -> Result<Writer<O>, String> {
        let o = &mut out;
        let joint_states = add_channel(o, &schema::JOINT_STATE, "/joint_states", false)?;
        let torque = add_channel(o, &schema::JOINT_STATE, "/imp/torque", false)?;
        let tf = add_channel(o, &schema::TF_MESSAGE, "/tf", false)?;
        let tf_static = add_channel(o, &schema::TF_MESSAGE, "/tf_static", true)?;
        let description = add_channel(o, &schema::STRING, "/robot_description", true)?;
        let phase = add_channel(o, &schema::STRING, "/imp/phase", false)?;
        let captures = if layout.captures.is_empty() {
            None
        } else {
            let ch = add_channel(o, &schema::STRING, "/imp/captures", false)?;
            Some((ch, StringMsg::default()))
        };
        let probes = layout
            .probes
            .iter()
            .map(|p| add_channel(o, &schema::FLOAT64, &format!("/imp/probe/{p}"), false))
            .collect::<Result<Vec<_>, _>>()?;
        let inputs = layout
            .inputs
            .iter()
            .map(|c| {
                let topic = format!("/imp/input/{}", c.name.replace('.', "/"));
                add_channel(o, &schema::FLOAT64, &topic, false)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut wrenches = Vec::with_capacity(layout.arms.len());
        for a in &layout.arms {
            let topic = format!("/imp/tip_wrench/{a}");
            let ch = add_channel(o, &schema::WRENCH_STAMPED, &topic, false)?;
            let mut msg = WrenchStamped::default();
            msg.header.frame_id = layout.root.clone();
            wrenches.push((ch, msg));
        }
        let tf_msg = TFMessage {
            transforms: layout
                .moving
                .iter()
                .map(|e| transform(&e.parent_name, &e.child_name))
                .collect(),
        };
        let refs = layout
            .refs
            .iter()
            .map(|r| TFMessage {
                transforms: vec![transform(&r.parent, &r.name)],
            })
            .collect();
        let data = Data::new(&model);
        Ok(Writer {
            out,
            joint_states: (joint_states, joint_state(&layout.joints)),
            torque: (torque, joint_state(&layout.joints)),
            tf: (tf, tf_msg),
            tf_static,
            description,
            refs,
            probes,
            inputs,
            wrenches,
            phase: (phase, StringMsg::default()),
            captures,
            bridge: None,
            events: None,
            layout,
            model,
            data,
            urdf,
            buf: Vec::with_capacity(4096),
            messages: 0,
            error: None,
            last_phase: None,
        })
    }

    /// Writes every sample from `rx` and returns each to the pool, until the tick side closes
    /// the queue; then finishes the file. After a write error the rest is returned unwritten.
    pub(super) fn run(
        mut self,
        (rx, notes): (Receiver<Box<Sample>>, Receiver<Note>),
        free: SyncSender<Box<Sample>>,
    ) -> WriterReport {
        let started = self.write_latched();
        self.note(started);
        // Polled rather than blocking on `recv`: a receiver parked in `recv` makes every send
        // a futex wake-up, a system call on the tick thread for each sample.
        loop {
            while let Ok(n) = notes.try_recv() {
                if self.error.is_none() {
                    let r = self.write_note(&n);
                    self.note(r);
                }
            }
            let s = match rx.try_recv() {
                Ok(s) => s,
                Err(TryRecvError::Empty) => {
                    std::thread::sleep(POLL);
                    continue;
                }
                Err(TryRecvError::Disconnected) => {
                    // The notes sent last (the final stop's) come after the last sample.
                    while let Ok(n) = notes.try_recv() {
                        if self.error.is_none() {
                            let r = self.write_note(&n);
                            self.note(r);
                        }
                    }
                    break;
                }
            };
            if self.error.is_none() {
                let r = self.write_sample(&s);
                self.note(r);
            }
            // The pool is as large as the channel, so this never blocks.
            let _ = free.send(s);
        }
        if self.error.is_none() {
            let r = self.out.finish();
            self.note(r);
        }
        WriterReport {
            messages: self.messages,
            error: self.error,
        }
    }

    /// Writes a bridge note, adding its channels the first time.
    fn write_note(&mut self, note: &Note) -> Result<(), String> {
        let (out, buf, n) = (&mut self.out, &mut self.buf, &mut self.messages);
        match note {
            Note::Figures(t, f) => {
                if self.bridge.is_none() {
                    let chs = BRIDGE_FIGURES
                        .iter()
                        .map(|name| {
                            let topic = format!("/imp/bridge/{name}");
                            add_channel(out, &schema::FLOAT64, &topic, false)
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    self.bridge = Some(chs);
                }
                let t_ns = (t.max(0.0) * 1e9).round() as u64;
                for (ch, v) in self.bridge.iter_mut().flatten().zip(f.values) {
                    Self::put(out, buf, n, ch, t_ns, &Float64 { data: v })?;
                }
            }
            Note::Event(t, text) => {
                if self.events.is_none() {
                    let topic = "/imp/bridge/events";
                    self.events = Some(add_channel(out, &schema::STRING, topic, false)?);
                }
                let t_ns = (t.max(0.0) * 1e9).round() as u64;
                let msg = StringMsg { data: text.clone() };
                if let Some(ch) = self.events.as_mut() {
                    Self::put(out, buf, n, ch, t_ns, &msg)?;
                }
            }
        }
        Ok(())
    }

    fn note(&mut self, r: Result<(), String>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    fn put<T: Serialize>(
        out: &mut O,
        buf: &mut Vec<u8>,
        messages: &mut u64,
        ch: &mut Channel,
        t_ns: u64,
        msg: &T,
    ) -> Result<(), String> {
        write_cdr(buf, msg)?;
        out.write(ch.id, ch.seq, t_ns, buf)?;
        ch.seq = ch.seq.wrapping_add(1);
        *messages += 1;
        Ok(())
    }

    /// `/robot_description` and `/tf_static`, once, at time 0.
    fn write_latched(&mut self) -> Result<(), String> {
        let (out, buf, n) = (&mut self.out, &mut self.buf, &mut self.messages);
        if let Some(urdf) = &self.urdf {
            let msg = StringMsg {
                data: urdf.to_string(),
            };
            Self::put(out, buf, n, &mut self.description, 0, &msg)?;
        }
        let q = self.model.neutral();
        calc_forward_kinematics(&self.model, &mut self.data, q.as_slice());
        let mut msg = TFMessage {
            transforms: self
                .layout
                .fixed
                .iter()
                .map(|e| transform(&e.parent_name, &e.child_name))
                .collect(),
        };
        for (ts, e) in msg.transforms.iter_mut().zip(&self.layout.fixed) {
            ts.transform = relative(&self.data, e);
        }
        Self::put(out, buf, n, &mut self.tf_static, 0, &msg)
    }

    fn write_sample(&mut self, s: &Sample) -> Result<(), String> {
        let t_ns = (s.t.max(0.0) * 1e9).round() as u64;
        let stamp = Time::from_nanos(t_ns.min(i64::MAX as u64) as i64);
        let (out, buf, n) = (&mut self.out, &mut self.buf, &mut self.messages);
        let (ch, js) = &mut self.joint_states;
        js.header.stamp = stamp;
        refill(&mut js.position, &s.q);
        refill(&mut js.velocity, &s.qd);
        Self::put(out, buf, n, ch, t_ns, js)?;
        let (ch, tau) = &mut self.torque;
        tau.header.stamp = stamp;
        refill(&mut tau.effort, &s.tau);
        Self::put(out, buf, n, ch, t_ns, tau)?;
        calc_forward_kinematics(&self.model, &mut self.data, &s.q);
        let (ch, tf) = &mut self.tf;
        for (ts, e) in tf.transforms.iter_mut().zip(&self.layout.moving) {
            ts.header.stamp = stamp;
            ts.transform = relative(&self.data, e);
        }
        Self::put(out, buf, n, ch, t_ns, tf)?;
        for (msg, r) in self.refs.iter_mut().zip(&s.refs) {
            let (Some(ts), Some((p, q))) = (msg.transforms.first_mut(), r) else {
                continue;
            };
            ts.header.stamp = stamp;
            ts.transform = Transform {
                translation: Vector3 {
                    x: p[0],
                    y: p[1],
                    z: p[2],
                },
                rotation: Quaternion {
                    x: q[0],
                    y: q[1],
                    z: q[2],
                    w: q[3],
                },
            };
            Self::put(out, buf, n, ch, t_ns, msg)?;
        }
        for (ch, v) in self.probes.iter_mut().zip(&s.probes) {
            Self::put(out, buf, n, ch, t_ns, &Float64 { data: *v })?;
        }
        for (ch, v) in self.inputs.iter_mut().zip(&s.inputs) {
            Self::put(out, buf, n, ch, t_ns, &Float64 { data: *v })?;
        }
        for ((ch, msg), w) in self.wrenches.iter_mut().zip(&s.wrenches) {
            let Some(w) = w else { continue };
            msg.header.stamp = stamp;
            msg.wrench = Wrench {
                force: Vector3 {
                    x: w[0],
                    y: w[1],
                    z: w[2],
                },
                torque: Vector3 {
                    x: w[3],
                    y: w[4],
                    z: w[5],
                },
            };
            Self::put(out, buf, n, ch, t_ns, msg)?;
        }
        if let Some((ch, msg)) = self.captures.as_mut() {
            for (c, slot) in &s.captured {
                msg.data = capture_text(self.layout.captures.get(*c), &self.layout.phases, slot);
                Self::put(out, buf, n, ch, t_ns, msg)?;
            }
        }
        if self.last_phase != Some(s.phase) {
            self.last_phase = Some(s.phase);
            let (ch, msg) = &mut self.phase;
            msg.data.clear();
            let phases = &self.layout.phases;
            match s.phase {
                PhaseCode::None => {}
                PhaseCode::Phase(k) => msg.data.push_str(phases.get(k).map_or("", String::as_str)),
                PhaseCode::SafeStop => msg.data.push_str("safe-stop"),
                // `BRANCH:PHASE` of each running branch, as in `left:reach_l right:grasp_r`.
                PhaseCode::Branches(_) => {
                    for (b, &k) in self.layout.branches.iter().zip(&s.lanes) {
                        let Some(p) = phases.get(k) else { continue };
                        if !msg.data.is_empty() {
                            msg.data.push(' ');
                        }
                        msg.data.push_str(b);
                        msg.data.push(':');
                        msg.data.push_str(p);
                    }
                }
            }
            if s.phase != PhaseCode::None {
                Self::put(out, buf, n, ch, t_ns, msg)?;
            }
        }
        Ok(())
    }
}

/// A capture as `/imp/captures` carries it: `{"name", "phase", "t_s", "value"}` for a number,
/// `"position_m"` and `"orientation_xyzw"` for a pose (NaN parts are `null`).
fn capture_text(
    name: Option<&String>,
    phases: &[String],
    slot: &crate::runtime::sequencer::CaptureSlot,
) -> String {
    let num = |v: f64| serde_json::json!(v.is_finite().then_some(v));
    let q = slot.orientation.coords;
    let mut v = serde_json::json!({
        "name": name,
        "phase": phases.get(slot.phase),
        "t_s": slot.t,
    });
    if slot.value.is_finite() || slot.position.x.is_nan() {
        v["value"] = num(slot.value);
    } else {
        v["position_m"] = serde_json::json!([slot.position.x, slot.position.y, slot.position.z]);
        v["orientation_xyzw"] = serde_json::json!([q.x, q.y, q.z, q.w]);
    }
    v.to_string()
}

/// An MCAP error with its causes (the I/O error under mcap's own message: "No space left on
/// device").
fn describe(e: &mcap::McapError) -> String {
    let mut text = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// Overwrites `v` with `from`, reusing its capacity.
fn refill(v: &mut Vec<f64>, from: &[f64]) {
    v.clear();
    v.extend_from_slice(from);
}

/// The child link's frame in the parent link's frame from the last forward kinematics.
fn relative(data: &Data, e: &TfEdge) -> Transform {
    let rel = data.frame_placement(e.parent).inverse() * data.frame_placement(e.child);
    let t = rel.translation.vector;
    let q = UnitQuaternion::from_rotation_matrix(&rel.rotation);
    Transform {
        translation: Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}
