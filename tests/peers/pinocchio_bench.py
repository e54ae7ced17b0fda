"""Times Pinocchio (Python bindings) on bench (a): FK + frame Jacobian (LOCAL_WORLD_ALIGNED) +
mass matrix for Baxter's left arm, all other joints locked (the URDF's other joints made fixed).

Usage: python pinocchio_bench.py BAXTER_URDF [--cpp]. Prints JSON with per-call times in
microseconds for the combined computation and for an empty binding call, to estimate the Python
overhead. With --cpp it also compiles pinocchio_bench.cpp against the wheel's Pinocchio
(needs g++ and the `cmeel-eigen` headers: `.venv/bin/pip install cmeel-eigen`) and adds the
C++ times in nanoseconds, on the same model (written out as text).
"""
import os
import subprocess
import sysconfig
import tempfile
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
    if "--cpp" in sys.argv:
        res.update(cpp_bench(model, q, fid))
    json.dump(res, sys.stdout)
    print()


def cpp_bench(model, q, fid):
    prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    tmp = tempfile.mkdtemp(prefix="imp-pinbench-")
    exe = os.path.join(tmp, "pinbench")
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "pinocchio_bench.cpp")
    lib = os.path.join(prefix, "lib")
    subprocess.run(
        ["g++", "-O3", "-DNDEBUG", "-std=c++17", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
         "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
         "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
         "-I" + os.path.join(prefix, "include"),
         "-I" + os.path.join(prefix, "include", "eigen3"), src, "-o", exe, "-L" + lib,
         "-Wl,-rpath," + lib, "-lpinocchio_default"],
        check=True,
    )
    lines = [str(model.njoints - 1)]
    num = lambda a: " ".join(repr(float(x)) for x in np.asarray(a).ravel())
    for i in range(1, model.njoints):
        j = model.joints[i]
        axis = {"JointModelRZ": [0, 0, 1], "JointModelRY": [0, 1, 0], "JointModelRX": [1, 0, 0]}.get(j.shortname())
        if axis is None:
            axis = j.extract().axis
        m = model.jointPlacements[i]
        y = model.inertias[i]
        lines.append(" ".join([model.names[i], str(model.parents[i]), num(axis), num(m.rotation), num(m.translation),
                               repr(float(y.mass)), num(y.lever), num(y.inertia)]))
    f = model.frames[fid]
    lines.append(" ".join([str(f.parentJoint), num(f.placement.rotation), num(f.placement.translation)]))
    lines.append(num(q))
    path = os.path.join(tmp, "model.txt")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    out = json.loads(subprocess.run([exe, path], check=True, capture_output=True, text=True).stdout)
    data = model.createData()
    M = pin.crba(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacement(model, data, fid)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    if abs(out["check_m00"] - M[0, 0]) > 1e-9 or abs(out["check_j10"] - J[1, 0]) > 1e-9:
        raise SystemExit(f"C++ model differs from the Python one: {out} vs {M[0, 0]}, {J[1, 0]}")
    return out


if __name__ == "__main__":
    main()
