"""Reference kinematics and dynamics from Pinocchio for imp's model tests.

Reads one JSON object on stdin:
  {"urdf": PATH, "dof_names": [...], "frames": [...], "configs": [[q in dof_names order], ...],
   "gravity": [gx, gy, gz], "mimic": false}
and prints one JSON object: for every config, the placement (translation, 3x3 rotation) and
LOCAL_WORLD_ALIGNED and LOCAL frame Jacobians of each frame, the mass matrix (crba) and the
gravity torques, all with joints in dof_names order.
"""
import json
import sys

import numpy as np
import pinocchio as pin


def main():
    req = json.load(sys.stdin)
    # With "mimic": true, <mimic> joints become Pinocchio mimic joints (dependent coordinates).
    model = pin.buildModelFromUrdf(req["urdf"], mimic=bool(req.get("mimic", False)))
    model.gravity.linear = np.array(req.get("gravity", [0.0, 0.0, -9.81]))
    data = model.createData()
    names = req["dof_names"]
    if model.nv != len(names):
        raise SystemExit(f"pinocchio has nv={model.nv}, imp has {len(names)} dofs")
    joints = [model.joints[model.getJointId(n)] for n in names]
    idx_v = [j.idx_v for j in joints]
    frame_ids = []
    for f in req["frames"]:
        fid = model.getFrameId(f, pin.BODY)
        if fid >= len(model.frames):
            raise SystemExit(f"pinocchio has no body frame {f}")
        frame_ids.append(fid)
    out = {"pin_dof_order": [model.names[i] for i in range(1, model.njoints)], "configs": []}
    for qv in req["configs"]:
        q = pin.neutral(model)
        for j, val in zip(joints, qv):
            if j.nq == 2:  # continuous joint: cos/sin pair
                q[j.idx_q] = np.cos(val)
                q[j.idx_q + 1] = np.sin(val)
            else:
                q[j.idx_q] = val
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        frames = {}
        for name, fid in zip(req["frames"], frame_ids):
            m = data.oMf[fid]
            jw = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, idx_v]
            jl = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, idx_v]
            frames[name] = {
                "translation": m.translation.tolist(),
                "rotation": m.rotation.tolist(),
                "quat_xyzw": pin.Quaternion(m.rotation).coeffs().tolist(),
                "jacobian_world": jw.tolist(),
                "jacobian_local": jl.tolist(),
            }
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        v = np.array([0.1 * (i + 1) * (-1) ** i for i in range(model.nv)])
        c = pin.rnea(model, data, q, v, np.zeros(model.nv)) - g
        out["configs"].append({
            "frames": frames,
            "mass_matrix": M[np.ix_(idx_v, idx_v)].tolist(),
            "gravity": g[idx_v].tolist(),
            "coriolis_v_pin_order": c.tolist(),
            "coriolis": c[idx_v].tolist(),
            "v": v[idx_v].tolist(),
        })
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
