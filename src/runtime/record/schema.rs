//! The ROS 2 message definitions a recording embeds, in the `ros2msg` schema encoding: a type's
//! own `.msg` text followed by each type it depends on, separated as `ros2 bag record -s mcap`
//! writes them (a line of 80 `=` and `MSG: pkg/Type`).

/// One message type: its `pkg/Type` name, its `.msg` fields and the types those fields name.
pub struct MsgDef {
    pub name: &'static str,
    pub text: &'static str,
    pub deps: &'static [&'static MsgDef],
}

impl MsgDef {
    /// The schema name MCAP readers and rosbag2 expect: `pkg/msg/Type`.
    pub fn schema_name(&self) -> String {
        match self.name.split_once('/') {
            Some((pkg, ty)) => format!("{pkg}/msg/{ty}"),
            None => self.name.to_string(),
        }
    }

    /// The full definition: this type's text, then every dependency once, depth first.
    pub fn full_text(&self) -> String {
        let mut seen: Vec<&'static str> = Vec::new();
        let mut out = String::from(self.text);
        for d in self.deps {
            append(d, &mut seen, &mut out);
        }
        out
    }
}

fn append(def: &'static MsgDef, seen: &mut Vec<&'static str>, out: &mut String) {
    if seen.contains(&def.name) {
        return;
    }
    seen.push(def.name);
    out.push_str(&"=".repeat(80));
    out.push_str("\nMSG: ");
    out.push_str(def.name);
    out.push('\n');
    out.push_str(def.text);
    for d in def.deps {
        append(d, seen, out);
    }
}

pub static TIME: MsgDef = MsgDef {
    name: "builtin_interfaces/Time",
    text: "int32 sec\nuint32 nanosec\n",
    deps: &[],
};

pub static HEADER: MsgDef = MsgDef {
    name: "std_msgs/Header",
    text: "builtin_interfaces/Time stamp\nstring frame_id\n",
    deps: &[&TIME],
};

pub static JOINT_STATE: MsgDef = MsgDef {
    name: "sensor_msgs/JointState",
    text: "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    deps: &[&HEADER],
};

pub static VECTOR3: MsgDef = MsgDef {
    name: "geometry_msgs/Vector3",
    text: "float64 x\nfloat64 y\nfloat64 z\n",
    deps: &[],
};

pub static QUATERNION: MsgDef = MsgDef {
    name: "geometry_msgs/Quaternion",
    text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    deps: &[],
};

pub static TRANSFORM: MsgDef = MsgDef {
    name: "geometry_msgs/Transform",
    text: "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    deps: &[&VECTOR3, &QUATERNION],
};

pub static TRANSFORM_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/TransformStamped",
    text: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    deps: &[&HEADER, &TRANSFORM],
};

pub static TF_MESSAGE: MsgDef = MsgDef {
    name: "tf2_msgs/TFMessage",
    text: "geometry_msgs/TransformStamped[] transforms\n",
    deps: &[&TRANSFORM_STAMPED],
};

pub static FLOAT64: MsgDef = MsgDef {
    name: "std_msgs/Float64",
    text: "float64 data\n",
    deps: &[],
};

pub static STRING: MsgDef = MsgDef {
    name: "std_msgs/String",
    text: "string data\n",
    deps: &[],
};

pub static WRENCH: MsgDef = MsgDef {
    name: "geometry_msgs/Wrench",
    text: "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
    deps: &[&VECTOR3],
};

pub static WRENCH_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/WrenchStamped",
    text: "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
    deps: &[&HEADER, &WRENCH],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dependencies_follow_once_after_separators() {
        let text = TF_MESSAGE.full_text();
        assert!(text.starts_with("geometry_msgs/TransformStamped[] transforms\n"));
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            names,
            [
                "geometry_msgs/TransformStamped",
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Transform",
                "geometry_msgs/Vector3",
                "geometry_msgs/Quaternion"
            ]
        );
        let sep = "=".repeat(80);
        assert_eq!(text.lines().filter(|l| *l == sep).count(), names.len());
        assert_eq!(TF_MESSAGE.schema_name(), "tf2_msgs/msg/TFMessage");
    }
}
