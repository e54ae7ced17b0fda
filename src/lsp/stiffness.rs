//! The net endpoint stiffness of a Cartesian element (one that holds the tip, `Hold::Tip`) for its hover, as `imp analyze` computes it:
//! k_net = Kx + (J Kq⁻¹ Jᵀ)⁻¹ at the arm's `start` pose, with Kq the joint springs on the same
//! arm that are on together with the element at the start of the first phase it is on in.

use super::state::Doc;
use crate::check::elements::Hold;
use crate::check::lints::active_at_phase_start;
use crate::model::analysis::{AnalysisRequest, analyze};

/// Markdown lines with k_net for the element `name`, when it is Cartesian and the script checked
/// cleanly against a loaded model.
pub fn k_net(doc: &Doc, name: &str) -> Option<String> {
    let program = doc.check.program.as_ref()?;
    let model = doc.check.model.as_ref()?;
    let e = program.elements.iter().position(|e| e.name.node == name)?;
    let Hold::Tip {
        arm: arm_id,
        stiffness: kx_full,
    } = program.elements[e].kind.hold()
    else {
        return None;
    };
    let arm = program.robot.arms.get(arm_id.0)?;
    let (q, at) = match &arm.start {
        Some(s) if s.node.len() == arm.joints.len() => (s.node.clone(), "the arm's `start` pose"),
        _ => (
            vec![0.0; arm.joints.len()],
            "q = 0 (the arm has no `start`)",
        ),
    };
    let kx: Vec<f64> = (0..6).map(|i| kx_full[(i, i)]).collect();
    let mut kq = vec![0.0; arm.joints.len()];
    let mut with = Vec::new();
    if let Some(row) = active_at_phase_start(program)
        .into_iter()
        .find(|r| r.get(e) == Some(&true))
    {
        for (j, other) in program.elements.iter().enumerate() {
            if let Hold::Joints { arm, stiffness } = other.kind.hold()
                && arm == arm_id
                && row.get(j) == Some(&true)
                && stiffness.nrows() == kq.len()
            {
                for (i, k) in kq.iter_mut().enumerate() {
                    *k += stiffness[(i, i)];
                }
                with.push(format!("`{}`", other.name.node));
            }
        }
    }
    let req = AnalysisRequest {
        tip: arm.tip.node.clone(),
        base: Some(arm.base.node.clone()),
        joints: arm.joints.clone(),
        q,
        kx: Some(kx),
        kq: (!with.is_empty()).then_some(kq),
        ..AnalysisRequest::default()
    };
    let a = analyze(&model.model, &req).ok()?;
    let Some(k) = a.k_net else {
        return Some(format!(
            "k_net at {at}: not defined ({})",
            a.warnings
                .first()
                .map_or("singular", |w| w.message.as_str())
        ));
    };
    let d: Vec<String> = (0..k.nrows().min(6))
        .map(|i| format!("{:.4}", k[(i, i)]))
        .collect();
    let joints = if with.is_empty() {
        "no joint spring on with it".to_string()
    } else {
        format!("with {}", with.join(", "))
    };
    Some(format!(
        "k_net = Kx + (J Kq⁻¹ Jᵀ)⁻¹ at {at}, {joints}: diagonal [{}] (N/m ×3, Nm/rad ×3)",
        d.join(", ")
    ))
}
