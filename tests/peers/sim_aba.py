"""Reference joint accelerations for the simulator tests, from Pinocchio.

Reads a JSON request on stdin: {"urdf", "joints", "q", "qd", "tau", "damping", "armature", "dt"}
(all vectors in the order of "joints"), and optionally "locked": joints the simulator holds still,
locked at zero here. Gravity is zero (the simulated robot compensates it).
Prints {"a_exact": ..., "a_implicit": ..., "a_aba_check": ...}:
  a_exact    = (M + A)^-1 (tau - C(q, qd) qd - D qd)
  a_implicit = (M + A + dt D)^-1 (tau - C(q, qd) qd - D qd)   (damping made implicit, as Rapier does)
  a_aba_check = pin.aba with A = D = 0, to cross-check M and the bias terms.
"""
import json
import sys

import numpy as np
import pinocchio as pin

req = json.load(sys.stdin)
model = pin.buildModelFromUrdf(req["urdf"])
locked = [model.getJointId(n) for n in req.get("locked", []) if model.existJointName(n)]
if locked:
    model = pin.buildReducedModel(model, locked, pin.neutral(model))
model.gravity.setZero()
data = model.createData()
names = req["joints"]
idx = []
for n in names:
    if not model.existJointName(n):
        sys.exit(f"pinocchio model has no joint {n}")
    jid = model.getJointId(n)
    if model.joints[jid].nv != 1:
        sys.exit(f"joint {n} has {model.joints[jid].nv} dofs")
    idx.append(model.joints[jid].idx_v)
if sorted(idx) != list(range(model.nv)):
    sys.exit(f"joint list does not cover the model's {model.nv} dofs")


def to_pin(v):
    out = np.zeros(model.nv)
    for k, i in enumerate(idx):
        out[i] = v[k]
    return out


def from_pin(v):
    return [float(v[i]) for i in idx]


q = to_pin(req["q"])
qd = to_pin(req["qd"])
tau = to_pin(req["tau"])
D = to_pin(req["damping"])
A = to_pin(req["armature"])
dt = float(req["dt"])
model.armature[:] = 0.0
M = pin.crba(model, data, q)
M = np.triu(M) + np.triu(M, 1).T
nle = pin.nonLinearEffects(model, data, q, qd)
rhs = tau - nle - D * qd
a_exact = np.linalg.solve(M + np.diag(A), rhs)
a_implicit = np.linalg.solve(M + np.diag(A + dt * D), rhs)
a_aba = pin.aba(model, data, q, qd, tau)
print(json.dumps({
    "a_exact": from_pin(a_exact),
    "a_implicit": from_pin(a_implicit),
    "a_aba_check": from_pin(a_aba),
    "a_aba_check_from_M": from_pin(np.linalg.solve(M, tau - nle)),
}))
