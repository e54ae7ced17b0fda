//! Building a [`Model`] from URDF text with `urdf-rs`, and turning every problem in the file into
//! an `imp::urdf-*` diagnostic that names the file and element and points into the text.

use super::resolve::PackagePath;
use super::spatial::Inertia;
use super::tree::urdf_pose_matrix;
use super::{BodyId, Frame, Joint, JointKind, JointLimits, Mimic, Model};
use crate::diagnostics::{Diagnostic, SourceFile};
use crate::span::Span;
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Options for building a model.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Movable joints to treat as fixed at the given position (like Pinocchio's reduced models).
    /// Mimic joints that follow a locked joint are locked with it.
    pub locked: Vec<(String, f64)>,
    /// Gravity in the root frame; `[0, 0, -9.81]` when `None`.
    pub gravity: Option<Vector3<f64>>,
}

impl Model {
    /// Builds a model from URDF text; `source_name` names the file in diagnostics.
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<Model, Diagnostic> {
        Self::from_urdf_str_with(text, source_name, &LoadOptions::default())
    }

    /// Like [`Model::from_urdf_str`], with options (locked joints, gravity).
    pub fn from_urdf_str_with(
        text: &str,
        source_name: &str,
        options: &LoadOptions,
    ) -> Result<Model, Diagnostic> {
        let src = SourceFile::new(source_name, text);
        let robot = Arc::new(urdf_rs::read_from_string(text).map_err(|e| parse_error(&src, &e))?);
        Builder::new(&robot, &src, options)?.build(robot.clone())
    }

    /// Reads and builds a model from a robot description file: URDF, or xacro (`.xacro`, expanded
    /// with `xacro_args`, each `name:=value`, see [`super::xacro`]).
    pub fn from_description(
        path: &Path,
        xacro_args: &[String],
        packages: &PackagePath,
    ) -> Result<Model, Diagnostic> {
        if super::xacro::is_xacro(path) {
            let text = super::xacro::expand(path, xacro_args, packages)?;
            return Self::from_urdf_str(&text, &path.display().to_string());
        }
        Self::from_urdf_file(path)
    }

    /// Reads and builds a model from a URDF file.
    pub fn from_urdf_file(path: &Path) -> Result<Model, Diagnostic> {
        Self::from_urdf_file_with(path, &LoadOptions::default())
    }

    /// Like [`Model::from_urdf_file`], with options.
    pub fn from_urdf_file_with(path: &Path, options: &LoadOptions) -> Result<Model, Diagnostic> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Diagnostic::error(
                "imp::urdf-unreadable",
                format!("cannot read URDF file `{}`: {e}", path.display()),
            )
            .with_help("check the path; `package://` URIs resolve through ROS_PACKAGE_PATH or AMENT_PREFIX_PATH")
        })?;
        Self::from_urdf_str_with(&text, &path.display().to_string(), options)
    }

    /// Resolves `uri` (`package://`, `file://` or a path) and builds the model.
    pub fn from_uri(uri: &str, packages: &PackagePath) -> Result<Model, Diagnostic> {
        Self::from_uri_with(uri, packages, &LoadOptions::default())
    }

    /// Like [`Model::from_uri`], with options.
    pub fn from_uri_with(
        uri: &str,
        packages: &PackagePath,
        options: &LoadOptions,
    ) -> Result<Model, Diagnostic> {
        let path = resolve_description(uri, packages)?;
        Self::from_urdf_file_with(&path, options)
    }
}

/// The file `uri` (`package://`, `file://` or a path) names, or `imp::urdf-not-found`.
pub fn resolve_description(uri: &str, packages: &PackagePath) -> Result<PathBuf, Diagnostic> {
    packages.resolve(uri, None).map_err(|e| {
        Diagnostic::error(
            "imp::urdf-not-found",
            format!("cannot find URDF `{uri}`: {e}"),
        )
        .with_help(e.help())
    })
}

/// The span of the opening tag `<tag ... name="name" ...>` in URDF text, if it can be found.
pub fn find_element_span(text: &str, tag: &str, name: &str) -> Option<Span> {
    let open = format!("<{tag}");
    let mut from = 0;
    while let Some(rel) = text[from..].find(&open) {
        let start = from + rel;
        let after = start + open.len();
        let boundary = text[after..]
            .chars()
            .next()
            .is_some_and(|c| c.is_whitespace() || c == '>' || c == '/');
        let end = text[start..]
            .find('>')
            .map_or(text.len(), |e| start + e + 1);
        if boundary {
            let head = &text[start..end];
            if attr_value(head, "name").as_deref() == Some(name) {
                return Some(Span::from_range(start..end));
            }
        }
        from = after;
    }
    None
}

/// The first `<tag ... link="link" ...>` after byte `from` (before the next `</joint>`).
fn element_after(text: &str, from: usize, tag: &str, link: &str) -> Option<Span> {
    let rest = text.get(from..)?;
    let limit = rest.find("</joint>").unwrap_or(rest.len());
    let open = format!("<{tag}");
    let mut i = 0;
    while let Some(rel) = rest[i..limit].find(&open) {
        let start = i + rel;
        let end = rest[start..]
            .find('>')
            .map_or(rest.len(), |e| start + e + 1);
        if attr_value(&rest[start..end], "link").as_deref() == Some(link) {
            return Some(Span::from_range(from + start..from + end));
        }
        i = start + open.len();
    }
    None
}

/// The value of attribute `attr` in the opening tag text `head`.
fn attr_value(head: &str, attr: &str) -> Option<String> {
    let mut from = 0;
    while let Some(rel) = head[from..].find(attr) {
        let i = from + rel;
        from = i + attr.len();
        let before_ok = i > 0 && head[..i].ends_with(|c: char| c.is_whitespace());
        let rest = head[from..].trim_start();
        if !before_ok || !rest.starts_with('=') {
            continue;
        }
        let rest = rest[1..].trim_start();
        let quote = rest.chars().next()?;
        if quote != '"' && quote != '\'' {
            continue;
        }
        let body = &rest[1..];
        let end = body.find(quote)?;
        return Some(body[..end].to_string());
    }
    None
}

/// Turns a urdf-rs error into a diagnostic, locating the problem where the message allows.
fn parse_error(src: &Arc<SourceFile>, e: &urdf_rs::UrdfError) -> Diagnostic {
    let msg = e.to_string();
    let text = &src.text;
    let mut d = Diagnostic::error(
        "imp::urdf-parse",
        format!("`{}` is not a valid URDF: {msg}", src.name),
    );
    // urdf-rs messages rarely carry positions, so locate the problem in the text directly.
    if let Some((span, what)) = locate_xml_problem(text) {
        d = d.with_label(span, what);
    } else if msg.contains("float") {
        if let Some(span) = find_bad_number(text) {
            d = d.with_label(span, "not a number");
        }
    } else if let Some(off) = position_in_message(&msg, text) {
        d = d.with_label(Span::from_range(off..(off + 1).min(text.len())), "here");
    } else if let Some(span) = quoted_value_span(&msg, text) {
        d = d.with_label(span, "this value");
    } else if let Some(span) = missing_field_span(&msg, text) {
        d = d.with_label(span, "in this element");
    }
    let help = if msg.contains("invalid float")
        || msg.contains("ParseFloat")
        || msg.contains("float")
    {
        "numbers must be plain decimals such as `0.5` or `-1e-3`, separated by spaces"
    } else if msg.contains("missing field") {
        "every <joint> needs <parent link=..> and <child link=..>; every <link> and <joint> needs a name"
    } else {
        "check that the file is well-formed XML with a single <robot> element"
    };
    d.with_help(help).with_source(src.clone())
}

/// Finds the first tag-nesting problem: a closing tag that does not match, or an unclosed tag.
fn locate_xml_problem(text: &str) -> Option<(Span, String)> {
    let mut stack: Vec<(&str, usize, usize)> = Vec::new();
    let mut i = 0;
    while let Some(rel) = text[i..].find('<') {
        let start = i + rel;
        let rest = &text[start..];
        if rest.starts_with("<!--") {
            i = start + rest.find("-->").map_or(rest.len(), |e| e + 3);
            continue;
        }
        if rest.starts_with("<?") || rest.starts_with("<!") {
            i = start + rest.find('>').map_or(rest.len(), |e| e + 1);
            continue;
        }
        let Some(e) = rest.find('>') else {
            return Some((
                Span::from_range(start..text.len()),
                "this tag is never closed with `>`".into(),
            ));
        };
        let end = start + e + 1;
        let inner = &text[start + 1..end - 1];
        i = end;
        if let Some(name) = inner.strip_prefix('/') {
            let name = name.trim();
            match stack.pop() {
                Some((open, _, _)) if open == name => {}
                Some((open, _, _)) => {
                    return Some((
                        Span::from_range(start..end),
                        format!("`</{name}>` closes `<{open}>`"),
                    ));
                }
                None => {
                    return Some((
                        Span::from_range(start..end),
                        format!("`</{name}>` has no opening tag"),
                    ));
                }
            }
        } else if !inner.ends_with('/') {
            let name = inner
                .split(|c: char| c.is_whitespace())
                .next()
                .unwrap_or("");
            stack.push((name, start, end));
        }
    }
    stack.pop().map(|(name, s, e)| {
        (
            Span::from_range(s..e),
            format!("`<{name}>` is never closed"),
        )
    })
}

/// Finds the first numeric attribute whose value is not a list of numbers.
fn find_bad_number(text: &str) -> Option<Span> {
    const NUMERIC: [&str; 22] = [
        "xyz",
        "rpy",
        "lower",
        "upper",
        "effort",
        "velocity",
        "value",
        "ixx",
        "ixy",
        "ixz",
        "iyy",
        "iyz",
        "izz",
        "damping",
        "friction",
        "multiplier",
        "offset",
        "size",
        "radius",
        "length",
        "rising",
        "falling",
    ];
    let mut best: Option<Span> = None;
    for attr in NUMERIC {
        for q in ['"', '\''] {
            let pat = format!(" {attr}={q}");
            let mut from = 0;
            while let Some(rel) = text[from..].find(&pat) {
                let vs = from + rel + pat.len();
                let Some(ve) = text[vs..].find(q).map(|e| vs + e) else {
                    break;
                };
                from = ve;
                let ok = text[vs..ve]
                    .split_whitespace()
                    .all(|t| t.parse::<f64>().is_ok());
                if !ok && best.is_none_or(|b| (vs as u32) < b.start) {
                    best = Some(Span::from_range(vs..ve));
                }
            }
        }
    }
    best
}

fn position_in_message(msg: &str, text: &str) -> Option<usize> {
    // e.g. "... at line 3 column 7" or "3:7".
    let lower = msg.to_ascii_lowercase();
    let li = lower.find("line ")?;
    let digits = |s: &str| -> Option<usize> {
        let d: String = s.chars().take_while(|c| c.is_ascii_digit()).collect();
        d.parse().ok()
    };
    let line = digits(&lower[li + 5..])?;
    let col = lower[li..]
        .find("column ")
        .and_then(|ci| digits(&lower[li + ci + 7..]))
        .unwrap_or(1);
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let c = col.saturating_sub(1).min(l.len());
            return Some(off + c);
        }
        off += l.len();
    }
    None
}

fn quoted_value_span(msg: &str, text: &str) -> Option<Span> {
    for q in ['"', '`', '\''] {
        let mut parts = msg.split(q);
        parts.next();
        while let Some(v) = parts.next() {
            if !v.is_empty() && !v.contains('\n') {
                let needle = format!("\"{v}\"");
                if let Some(i) = text.find(&needle) {
                    return Some(Span::from_range(i + 1..i + 1 + v.len()));
                }
                if let Some(i) = text.find(v) {
                    return Some(Span::from_range(i..i + v.len()));
                }
            }
            parts.next();
        }
    }
    None
}

fn missing_field_span(msg: &str, text: &str) -> Option<Span> {
    if !msg.contains("missing field") {
        return None;
    }
    let i = text.find("<robot")?;
    let end = text[i..].find('>').map_or(text.len(), |e| i + e + 1);
    Some(Span::from_range(i..end))
}

fn joint_motion(kind: &JointKind, value: f64) -> IsometryMatrix3<f64> {
    match kind {
        JointKind::Revolute { axis } => IsometryMatrix3::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), value),
        ),
        JointKind::Prismatic { axis } => {
            IsometryMatrix3::from_parts(Translation3::from(axis * value), Rotation3::identity())
        }
    }
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    src: &'a Arc<SourceFile>,
    options: &'a LoadOptions,
    children: HashMap<&'a str, Vec<usize>>,
    links: HashMap<&'a str, usize>,
    /// Joint index -> lock position for joints treated as fixed.
    locked: HashMap<usize, f64>,
    joints: Vec<Joint>,
    inertias: Vec<Inertia>,
    frames: Vec<Frame>,
    /// URDF joint index of each body's joint.
    body_urdf_joint: Vec<usize>,
}

impl<'a> Builder<'a> {
    fn err(
        &self,
        code: &'static str,
        msg: String,
        tag: &str,
        name: &str,
        help: &str,
    ) -> Diagnostic {
        let mut d = Diagnostic::error(code, format!("{}: {msg}", self.src.name));
        if let Some(span) = find_element_span(&self.src.text, tag, name) {
            d = d.with_label(span, format!("<{tag} name=\"{name}\">"));
        }
        d.with_help(help).with_source(self.src.clone())
    }

    fn new(
        robot: &'a urdf_rs::Robot,
        src: &'a Arc<SourceFile>,
        options: &'a LoadOptions,
    ) -> Result<Self, Diagnostic> {
        let mut b = Builder {
            robot,
            src,
            options,
            children: HashMap::new(),
            links: HashMap::new(),
            locked: HashMap::new(),
            joints: Vec::new(),
            inertias: Vec::new(),
            frames: Vec::new(),
            body_urdf_joint: Vec::new(),
        };
        b.validate()?;
        Ok(b)
    }

    /// Checks the URDF is a tree imp can load: links, then each joint, one root, locks and mimics.
    fn validate(&mut self) -> Result<(), Diagnostic> {
        self.validate_links()?;
        let mut joint_names = HashSet::new();
        let mut parent_of: HashMap<&'a str, usize> = HashMap::new();
        for (ji, j) in self.robot.joints.iter().enumerate() {
            self.validate_joint_links(ji, j, &mut joint_names, &mut parent_of)?;
            self.validate_joint_values(j)?;
            self.children
                .entry(j.parent.link.as_str())
                .or_default()
                .push(ji);
        }
        self.validate_one_root(&parent_of)?;
        self.resolve_locks_and_mimics()
    }

    /// At least one link, unique link names, valid inertials.
    fn validate_links(&mut self) -> Result<(), Diagnostic> {
        let robot = self.robot;
        if robot.links.is_empty() {
            let mut d = Diagnostic::error(
                "imp::urdf-empty",
                format!("{}: robot `{}` has no <link>", self.src.name, robot.name),
            )
            .with_help("a URDF needs at least one <link>")
            .with_source(self.src.clone());
            if let Some(i) = self.src.text.find("<robot") {
                let end = self.src.text[i..]
                    .find('>')
                    .map_or(self.src.text.len(), |e| i + e + 1);
                d.labels.push(crate::diagnostics::Label {
                    span: Span::from_range(i..end),
                    message: "this robot".into(),
                });
            }
            return Err(d);
        }
        for (i, l) in robot.links.iter().enumerate() {
            if self.links.insert(l.name.as_str(), i).is_some() {
                return Err(self.err(
                    "imp::urdf-duplicate-link",
                    format!("link `{}` is defined twice", l.name),
                    "link",
                    &l.name,
                    "give every <link> a unique name",
                ));
            }
            self.check_inertial(l)?;
        }
        Ok(())
    }

    /// A joint's name is unique and its parent and child links exist, the child having no other parent.
    fn validate_joint_links(
        &self,
        ji: usize,
        j: &'a urdf_rs::Joint,
        joint_names: &mut HashSet<&'a str>,
        parent_of: &mut HashMap<&'a str, usize>,
    ) -> Result<(), Diagnostic> {
        let robot = self.robot;
        if !joint_names.insert(j.name.as_str()) {
            return Err(self.err(
                "imp::urdf-duplicate-joint",
                format!("joint `{}` is defined twice", j.name),
                "joint",
                &j.name,
                "give every <joint> a unique name",
            ));
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !self.links.contains_key(link.as_str()) {
                let mut d = self.err(
                    "imp::urdf-unknown-link",
                    format!("joint `{}` names unknown {role} link `{link}`", j.name),
                    "joint",
                    &j.name,
                    &format!("define <link name=\"{link}\"/> or fix the joint's <{role} link=...>"),
                );
                // Point at the <parent>/<child> element itself when it can be found.
                if let Some(inner) = d
                    .labels
                    .first()
                    .and_then(|l| element_after(&self.src.text, l.span.end as usize, role, link))
                {
                    let joint = d.labels.remove(0);
                    d.labels.insert(
                        0,
                        crate::diagnostics::Label {
                            span: inner,
                            message: format!("no link named `{link}`"),
                        },
                    );
                    d.labels.push(joint);
                }
                return Err(d);
            }
        }
        if let Some(prev) = parent_of.insert(j.child.link.as_str(), ji) {
            return Err(self.err(
                "imp::urdf-two-parents",
                format!(
                    "link `{}` is the child of both `{}` and `{}`; a URDF must be a tree",
                    j.child.link, robot.joints[prev].name, j.name
                ),
                "joint",
                &j.name,
                "closed loops are not allowed in URDF; remove one of the joints",
            ));
        }
        Ok(())
    }

    /// A joint's type is supported and its origin, axis and limits are numbers.
    fn validate_joint_values(&self, j: &urdf_rs::Joint) -> Result<(), Diagnostic> {
        match j.joint_type {
            urdf_rs::JointType::Fixed
            | urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic => {}
            ref other => {
                return Err(self.err(
                    "imp::urdf-unsupported-joint",
                    format!("joint `{}` has unsupported type {other:?}", j.name),
                    "joint",
                    &j.name,
                    "imp supports fixed, revolute, continuous and prismatic joints",
                ));
            }
        }
        let finite = j
            .origin
            .xyz
            .0
            .iter()
            .chain(j.origin.rpy.0.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(self.err(
                "imp::urdf-bad-number",
                format!("joint `{}` has a non-finite <origin>", j.name),
                "joint",
                &j.name,
                "origins must be finite numbers",
            ));
        }
        if j.joint_type != urdf_rs::JointType::Fixed {
            let a = Vector3::from(j.axis.xyz.0);
            if !a.iter().all(|v| v.is_finite()) || a.norm() <= 1e-12 {
                return Err(self.err(
                    "imp::urdf-bad-axis",
                    format!(
                        "joint `{}` has axis {:?}, which has no direction",
                        j.name, j.axis.xyz.0
                    ),
                    "joint",
                    &j.name,
                    "give the joint a non-zero <axis xyz=\"...\"/>",
                ));
            }
        }
        if j.limit.lower.is_nan() || j.limit.upper.is_nan() || j.limit.effort.is_nan() {
            return Err(self.err(
                "imp::urdf-bad-number",
                format!("joint `{}` has a NaN limit", j.name),
                "joint",
                &j.name,
                "limits must be numbers",
            ));
        }
        Ok(())
    }

    /// Exactly one root, and every link reachable from it (a cycle leaves links unreachable).
    fn validate_one_root(&self, parent_of: &HashMap<&'a str, usize>) -> Result<(), Diagnostic> {
        let robot = self.robot;
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !parent_of.contains_key(n))
            .collect();
        if roots.len() != 1 {
            if roots.is_empty() {
                let j = &robot.joints[0];
                return Err(self.err(
                    "imp::urdf-cycle",
                    "every link is some joint's child, so the joints form a cycle and there is no root link".into(),
                    "joint",
                    &j.name,
                    "a URDF must be a tree with one root link; remove a joint that closes the loop",
                ));
            }
            return Err(self.err(
                "imp::urdf-many-roots",
                format!(
                    "the links form {} separate trees (roots {})",
                    roots.len(),
                    roots
                        .iter()
                        .map(|r| format!("`{r}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                "link",
                roots[1],
                "connect every link to the root with a joint (a fixed joint if it does not move)",
            ));
        }
        Ok(())
    }

    /// Locks, including mimic joints that follow a locked joint.
    fn resolve_locks_and_mimics(&mut self) -> Result<(), Diagnostic> {
        let robot = self.robot;
        let by_name: HashMap<&str, usize> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        for (name, value) in &self.options.locked {
            let Some(&ji) = by_name.get(name.as_str()) else {
                return Err(Diagnostic::error(
                    "imp::unknown-joint",
                    format!("{}: cannot lock unknown joint `{name}`", self.src.name),
                )
                .with_help("lock only joints that the URDF defines"));
            };
            self.locked.insert(ji, *value);
        }
        for (ji, j) in robot.joints.iter().enumerate() {
            if let Some(m) = &j.mimic {
                let Some(&mi) = by_name.get(m.joint.as_str()) else {
                    return Err(self.err(
                        "imp::urdf-bad-mimic",
                        format!("joint `{}` mimics unknown joint `{}`", j.name, m.joint),
                        "joint",
                        &j.name,
                        "a <mimic joint=...> must name a movable joint of the same URDF",
                    ));
                };
                if robot.joints[mi].joint_type == urdf_rs::JointType::Fixed {
                    return Err(self.err(
                        "imp::urdf-bad-mimic",
                        format!("joint `{}` mimics fixed joint `{}`", j.name, m.joint),
                        "joint",
                        &j.name,
                        "a <mimic joint=...> must name a movable joint",
                    ));
                }
                let (master, mult, off) = self.resolve_mimic(ji, &by_name)?;
                if let Some(&v) = self.locked.get(&master) {
                    self.locked.entry(ji).or_insert(mult * v + off);
                }
            }
        }
        Ok(())
    }

    /// Follows mimic links to the independent joint: (joint index, multiplier, offset).
    fn resolve_mimic(
        &self,
        ji: usize,
        by_name: &HashMap<&str, usize>,
    ) -> Result<(usize, f64, f64), Diagnostic> {
        let (mut cur, mut mult, mut off) = (ji, 1.0, 0.0);
        let mut seen = HashSet::new();
        while let Some(m) = &self.robot.joints[cur].mimic {
            if !seen.insert(cur) {
                let name = &self.robot.joints[ji].name;
                return Err(self.err(
                    "imp::urdf-bad-mimic",
                    format!("mimic joints starting at `{name}` follow each other in a cycle"),
                    "joint",
                    name,
                    "one joint of a mimic group must be independent",
                ));
            }
            let Some(&next) = by_name.get(m.joint.as_str()) else {
                let name = &self.robot.joints[cur].name;
                return Err(self.err(
                    "imp::urdf-bad-mimic",
                    format!("joint `{name}` mimics unknown joint `{}`", m.joint),
                    "joint",
                    name,
                    "a <mimic joint=...> must name a movable joint of the same URDF",
                ));
            };
            let k = m.multiplier.unwrap_or(1.0);
            let o = m.offset.unwrap_or(0.0);
            // q_cur = k q_next + o, and q_ji = mult q_cur + off.
            off += mult * o;
            mult *= k;
            cur = next;
        }
        Ok((cur, mult, off))
    }

    fn check_inertial(&self, l: &urdf_rs::Link) -> Result<(), Diagnostic> {
        let i = &l.inertial;
        let vals = [
            i.mass.value,
            i.inertia.ixx,
            i.inertia.ixy,
            i.inertia.ixz,
            i.inertia.iyy,
            i.inertia.iyz,
            i.inertia.izz,
        ];
        let pose_ok = i
            .origin
            .xyz
            .0
            .iter()
            .chain(i.origin.rpy.0.iter())
            .all(|v| v.is_finite());
        if !vals.iter().all(|v| v.is_finite()) || !pose_ok {
            return Err(self.err(
                "imp::urdf-bad-number",
                format!("link `{}` has a non-finite inertial value", l.name),
                "link",
                &l.name,
                "mass, inertia and origin must be finite numbers",
            ));
        }
        if i.mass.value < 0.0 {
            return Err(self.err(
                "imp::urdf-bad-inertia",
                format!("link `{}` has negative mass {}", l.name, i.mass.value),
                "link",
                &l.name,
                "masses must be zero or positive",
            ));
        }
        Ok(())
    }

    fn link_inertia(l: &urdf_rs::Link) -> Inertia {
        let i = &l.inertial;
        let t = &i.inertia;
        let local = Inertia {
            mass: i.mass.value,
            com: Vector3::zeros(),
            inertia_com: Matrix3::new(
                t.ixx, t.ixy, t.ixz, //
                t.ixy, t.iyy, t.iyz, //
                t.ixz, t.iyz, t.izz,
            ),
        };
        local.transformed(&urdf_pose_matrix(&i.origin))
    }

    fn build(mut self, urdf: Arc<urdf_rs::Robot>) -> Result<Model, Diagnostic> {
        let robot = self.robot;
        let root = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .find(|n| !robot.joints.iter().any(|j| j.child.link == *n))
            .unwrap_or(robot.links[0].name.as_str());
        self.inertias.push(Inertia::zero());
        enum Item<'r> {
            /// A link, the body it belongs to and its placement in that body's frame.
            Link(&'r str, usize, IsometryMatrix3<f64>),
            /// A joint, its parent body and its origin in that body's frame.
            Joint(usize, usize, IsometryMatrix3<f64>),
        }
        // Iterative depth-first walk, visiting children in file order, numbering bodies in preorder.
        let mut stack = vec![Item::Link(root, 0, IsometryMatrix3::identity())];
        while let Some(item) = stack.pop() {
            match item {
                Item::Link(link, body, placement) => {
                    let li = self.links[link];
                    let inertia = Self::link_inertia(&robot.links[li]).transformed(&placement);
                    self.inertias[body] = self.inertias[body].add(&inertia);
                    self.frames.push(Frame {
                        name: link.to_string(),
                        body: BodyId(body),
                        placement,
                    });
                    if let Some(kids) = self.children.get(link) {
                        for &ji in kids.iter().rev() {
                            let origin = placement * urdf_pose_matrix(&robot.joints[ji].origin);
                            stack.push(Item::Joint(ji, body, origin));
                        }
                    }
                }
                Item::Joint(ji, parent, origin) => {
                    let j = &robot.joints[ji];
                    let axis = Vector3::from(j.axis.xyz.0).normalize();
                    let kind = match j.joint_type {
                        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                            Some(JointKind::Revolute { axis })
                        }
                        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic { axis }),
                        _ => None,
                    };
                    match kind {
                        None => stack.push(Item::Link(&j.child.link, parent, origin)),
                        Some(kind) if self.locked.contains_key(&ji) => {
                            let m = joint_motion(&kind, self.locked[&ji]);
                            stack.push(Item::Link(&j.child.link, parent, origin * m));
                        }
                        Some(kind) => {
                            let body = self.joints.len() + 1;
                            self.joints.push(Joint {
                                name: j.name.clone(),
                                kind,
                                parent: BodyId(parent),
                                placement: origin,
                                dof: usize::MAX,
                                mimic: None,
                                limits: limits_of(j),
                            });
                            self.inertias.push(Inertia::zero());
                            self.body_urdf_joint.push(ji);
                            stack.push(Item::Link(
                                &j.child.link,
                                body,
                                IsometryMatrix3::identity(),
                            ));
                        }
                    }
                }
            }
        }
        // Independent degrees of freedom: the non-mimic movable joints in body order.
        let by_name: HashMap<&str, usize> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let mut dof_of_urdf: HashMap<usize, usize> = HashMap::new();
        let mut dof_names = Vec::new();
        let mut dof_bodies = Vec::new();
        for (bi, &ji) in self.body_urdf_joint.iter().enumerate() {
            if robot.joints[ji].mimic.is_none() {
                dof_of_urdf.insert(ji, dof_names.len());
                self.joints[bi].dof = dof_names.len();
                dof_names.push(robot.joints[ji].name.clone());
                dof_bodies.push(BodyId(bi + 1));
            }
        }
        let mut has_mimic = false;
        for bi in 0..self.joints.len() {
            let ji = self.body_urdf_joint[bi];
            if robot.joints[ji].mimic.is_some() {
                let (master, multiplier, offset) = self.resolve_mimic(ji, &by_name)?;
                let Some(&dof) = dof_of_urdf.get(&master) else {
                    let name = &robot.joints[ji].name;
                    return Err(self.err(
                        "imp::urdf-bad-mimic",
                        format!("joint `{name}` mimics a joint that is not movable"),
                        "joint",
                        name,
                        "a <mimic joint=...> must name a movable joint",
                    ));
                };
                has_mimic = true;
                self.joints[bi].dof = dof;
                self.joints[bi].mimic = Some(Mimic {
                    dof,
                    multiplier,
                    offset,
                });
            }
        }
        let mut supports: Vec<Vec<BodyId>> = vec![Vec::new()];
        for bi in 0..self.joints.len() {
            let mut s = supports[self.joints[bi].parent.0].clone();
            s.push(BodyId(bi + 1));
            supports.push(s);
        }
        Ok(Model {
            name: robot.name.clone(),
            joints: self.joints,
            inertias: self.inertias,
            frames: self.frames,
            dof_names,
            dof_bodies,
            gravity: self
                .options
                .gravity
                .unwrap_or_else(|| Vector3::new(0.0, 0.0, -9.81)),
            supports,
            has_mimic,
            tree: super::LinkTree::from_robot(robot),
            urdf,
            text: Arc::from(self.src.text.as_str()),
        })
    }
}

fn limits_of(j: &urdf_rs::Joint) -> JointLimits {
    let l = &j.limit;
    let unbounded = j.joint_type == urdf_rs::JointType::Continuous || l.lower >= l.upper;
    let (damping, friction) = j
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.damping, d.friction));
    let inf_if_zero = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
    JointLimits {
        lower: if unbounded {
            f64::NEG_INFINITY
        } else {
            l.lower
        },
        upper: if unbounded { f64::INFINITY } else { l.upper },
        effort: inf_if_zero(l.effort),
        velocity: inf_if_zero(l.velocity),
        damping,
        friction,
    }
}
