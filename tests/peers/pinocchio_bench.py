"""Times Pinocchio (Python bindings) on bench (a): FK + frame Jacobian (LOCAL_WORLD_ALIGNED) +
mass matrix for Baxter's left arm, all other joints locked (the URDF's other joints made fixed).

Usage: python pinocchio_bench.py BAXTER_URDF. Prints JSON with per-call times in microseconds
for the combined computation and for an empty binding call, to estimate the Python overhead.
"""
import json
import re
import sys
import timeit

import numpy as np
import pinocchio as pin

ARM = ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]
Q = [-0.0820, 0.2963, -1.3254, 1.7641, 0.4177, -1.1360, -1.7603]


def main():
    # Lock every other joint at zero by making it fixed (buildReducedModel refuses Baxter's
    # duplicate joint/link frame names such as `left_hand`).
    text = open(sys.argv[1]).read()

    def fix(m):
        tag = m.group(0)
        name = re.search(r'name="([^"]+)"', tag).group(1)
        return tag if name in ARM else re.sub(r'type="(revolute|continuous|prismatic)"', 'type="fixed"', tag)

    text = re.sub(r"<joint [^>]*>", fix, text)
    model = pin.buildModelFromXML(text)
    assert model.nv == 7, model.nv
    data = model.createData()
    q = np.zeros(model.nq)
    for n, v in zip(ARM, Q):
        q[model.joints[model.getJointId(n)].idx_q] = v
    fid = model.getFrameId("left_hand", pin.BODY)

    def tick():
        pin.computeJointJacobians(model, data, q)  # FK + joint Jacobians
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.crba(model, data, q)

    def fk():
        pin.forwardKinematics(model, data, q)

    def crba():
        pin.crba(model, data, q)

    def empty():
        model.nv  # an attribute access through the bindings

    res = {}
    n = 20000
    for name, f in [("tick", tick), ("forward_kinematics", fk), ("crba", crba), ("empty_binding_call", empty)]:
        best = min(timeit.repeat(f, number=n, repeat=5)) / n
        res[name + "_us"] = best * 1e6
    res["nv"] = model.nv
    json.dump(res, sys.stdout)
    print()


if __name__ == "__main__":
    main()
