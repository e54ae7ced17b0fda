"""Tests of the Python package `impscript`: checking, loading with params, `Program.run` against
`imp run`'s trace, a MuJoCo Panda driven by `Controller.tick`, bad input, and the cost of a tick.

Build the module into the venv first (`maturin develop`, as scripts/test.sh does), then
`source scripts/env.sh` (the Panda's `package://` URIs) and `pytest impscript/tests`.
"""

import csv
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

import impscript

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WIPE = os.path.join(ROOT, "tasks", "panda_wipe.imp")
PANDA = ["panda_joint%d" % i for i in range(1, 8)]
READY = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
sys.path.insert(0, os.path.join(ROOT, "tests", "peers"))
sys.path.insert(0, os.path.join(ROOT, "examples", "embed"))


def imp_binary():
    """The `imp` the workspace's debug (and test-profile) build made."""
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    exe = os.environ.get("IMP_BIN", os.path.join(target, "debug", "imp"))
    if not os.path.isfile(exe):
        pytest.fail("no imp binary at %s: build it with `cargo build`, or set IMP_BIN" % exe)
    return exe


@pytest.fixture(scope="module")
def wipe():
    return impscript.load(WIPE)


def test_check_gives_the_diagnostics_of_imp_check(tmp_path):
    assert all(d.severity == "warning" for d in impscript.check(WIPE))
    bad = tmp_path / "bad.imp"
    bad.write_text(open(WIPE).read().replace("target wipe_force", "target wipe_forse"))
    diags = impscript.check(str(bad))
    assert diags and diags[0].severity == "error" and diags[0].code.startswith("imp::"), diags
    out = subprocess.run([imp_binary(), "check", "--format", "json", str(bad)],
                         capture_output=True, text=True)
    want = json.loads(out.stdout)["diagnostics"]
    got = [dict(code=d.code, severity=d.severity, message=d.message, file=d.file, line=d.line,
                column=d.column, help=d.help) for d in diags]
    assert got == [{k: w[k] for k in got[0]} for w in want]
    text = impscript.check_text(bad.read_text(), name="bad.imp")
    assert [(d.code, d.line, d.file) for d in text] == [(d.code, d.line, "bad.imp") for d in diags]
    missing = impscript.check(os.path.join(ROOT, "no-such-file.imp"))
    assert [m.code for m in missing] == ["imp::unreadable-input"]


def test_load_gives_params_and_phases(wipe):
    assert wipe.phases == ["approach", "press", "load", "wipe", "lift"]
    assert wipe.params == {"table_z": 0.10, "k_press": 800.0, "wipe_force": 10.0}
    # A string in the script's units and a float in SI set the same value.
    a = impscript.load(WIPE, params={"table_z": "12 cm"})
    b = impscript.load(WIPE, params={"table_z": 0.12})
    assert a.params["table_z"] == pytest.approx(0.12) and b.params["table_z"] == a.params["table_z"]


def test_a_bad_script_raises_script_error_with_its_diagnostics(tmp_path):
    bad = tmp_path / "bad.imp"
    bad.write_text(open(WIPE).read().replace("phase press", "phase press press"))
    with pytest.raises(impscript.ScriptError) as e:
        impscript.load(str(bad))
    diags = e.value.diagnostics
    assert diags and diags[0].severity == "error", diags
    assert diags[0].code in str(e.value) or diags[0].message in str(e.value)
    with pytest.raises(impscript.ScriptError) as e:
        impscript.load(WIPE, params={"table_z": "40 cm"})  # outside `in [0, 0.3] m`
    assert any(d.code.startswith("imp::") for d in e.value.diagnostics)
    with pytest.raises(impscript.ScriptError) as e:
        impscript.load(WIPE, params={"no_such_param": 1.0})
    assert e.value.diagnostics[0].code == "imp::unknown-param"
    with pytest.raises(impscript.ScriptError) as e:
        impscript.load(WIPE, urdf=str(tmp_path / "missing.urdf"))
    assert e.value.diagnostics


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], list(zip(*rows[1:]))


def test_program_run_gives_imp_runs_trace_bit_for_bit(tmp_path, wipe):
    ours, cli = tmp_path / "py", tmp_path / "cli"
    run = wipe.run(seed=7, max_time=2.5, report=str(ours))
    subprocess.run([imp_binary(), "run", WIPE, "--seed", "7", "--max-time", "2.5", "--quiet",
                    "--report", str(cli)], check=True, capture_output=True)
    text = (ours / "trace.csv").read_bytes()
    assert text == (cli / "trace.csv").read_bytes()
    header, cols = read_csv(cli / "trace.csv")
    assert list(run.trace) == header
    for name, col in zip(header, cols):
        if name == "phase":
            assert list(run.trace[name]) == list(col)
        else:
            want = np.array([float(c) for c in col])
            assert np.array_equal(run.trace[name], want, equal_nan=True), name
    assert run.summary["seed"] == 7 and run.summary["ticks"] > 0
    assert run.outcome[0] == "failed" and "2.5" in run.outcome[1], run.outcome


def test_program_run_completes_the_wipe(wipe):
    run = wipe.run(seed=0)
    assert run.outcome == ("succeeded", ""), run.outcome
    assert [p["name"] for p in run.summary["phases"]] == wipe.phases
    assert run.trace["t"].dtype == np.float64 and len(run.trace["t"]) == len(run.trace["phase"])
    with pytest.raises(ValueError):
        wipe.run(backend="ros2")


def tool_wrench(mujoco, m, d, tool):
    """The world's force and torque on the tool (about its centre), base frame = world here."""
    w = np.zeros(6)
    centre = d.geom_xpos[tool]
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if tool not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f = c.frame.reshape(3, 3).T @ f6[:3]
        if c.geom1 == tool:
            f = -f
        w[:3] += f
        w[3:] += np.cross(c.pos - centre, f)
    return w


def panda_urdf():
    for var in ("AMENT_PREFIX_PATH", "ROS_PACKAGE_PATH"):
        for p in os.environ.get(var, "").split(":"):
            for sub in ("share/example-robot-data", "example-robot-data"):
                f = os.path.join(p, sub, "robots/panda_description/urdf/panda.urdf")
                if os.path.isfile(f):
                    return f
    pytest.fail("the Panda URDF: run `bash scripts/setup.sh` and `source scripts/env.sh`")


def test_a_mujoco_loop_completes_the_wipe_with_controller_tick(wipe):
    mujoco = pytest.importorskip("mujoco")
    from mujoco_urdf import load_spec
    from panda_mjcf import TABLE_CENTRE, TABLE_HALF, TCP_OFFSET, TOOL_RADIUS

    spec = load_spec(panda_urdf())
    spec.body("panda_link7").add_geom(name="tool", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                                      size=[TOOL_RADIUS, 0, 0], pos=TCP_OFFSET)
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=TABLE_HALF,
                            pos=TABLE_CENTRE)
    spec.option.timestep = 1e-3
    m = spec.compile()
    d = mujoco.MjData(m)
    hinges = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in hinges]
    qadr = np.array([m.jnt_qposadr[j] for j in hinges])
    vadr = np.array([m.jnt_dofadr[j] for j in hinges])
    d.qpos[qadr[:7]] = READY
    mujoco.mj_forward(m, d)
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "tool")
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")
    table_top = d.geom_xpos[table][2] + m.geom_size[table][2]

    ctrl = wipe.controller(names)
    # The wrist sensor low-passes the contact force (time constant 5 ms), as a force/torque
    # sensor does: MuJoCo's rigid sphere-on-table contact chatters (made one step in four to
    # six, ~70 N impulses), and the force held is the raw force's time average.
    alpha = m.opt.timestep / (0.005 + m.opt.timestep)
    wrench = np.zeros(6)
    clearance, wipe_force = np.inf, []
    while ctrl.status in ("ready", "running", "safe-stop"):
        mujoco.mj_step1(m, d)
        tau = ctrl.tick(d.time, d.qpos[qadr], d.qvel[vadr], wrench)
        d.qfrc_applied[:] = 0
        # The host cancels gravity, as a Franka does: panda_wipe.imp does not `compensate gravity`.
        d.qfrc_applied[vadr] = tau + d.qfrc_bias[vadr]
        mujoco.mj_step2(m, d)
        raw = tool_wrench(mujoco, m, d, tool)
        wrench += alpha * (raw - wrench)
        clearance = min(clearance, d.geom_xpos[tool][2] - TOOL_RADIUS - table_top)
        if ctrl.status == "running" and ctrl.phase == "wipe":
            wipe_force.append(raw[2])
        assert d.time < 60, "the task did not end"
    summary = ctrl.summary()
    probe = summary["probes"]["press"]["per_phase"]["wipe"]["mean"]
    print("\nMuJoCo loop: %s after %.3f s; wipe force (tip_force z, mean over the wipe) %.2f N "
          "(the table's contact force %.2f N); tool at most %.2f mm into the table"
          % (ctrl.status, d.time, probe, np.mean(wipe_force), -1e3 * min(clearance, 0)))
    assert ctrl.status == "succeeded", summary["safety"]
    assert summary["outcome"]["status"] == "succeeded"
    press = next(p for p in summary["phases"] if p["name"] == "press")
    assert press["ended_by"] == "condition", press
    assert clearance > -0.003, clearance
    # The script's `wipe_force` is 10 N.
    assert abs(np.mean(wipe_force) - 10.0) < 1.0, np.mean(wipe_force)
    # After the end: zero torques, the status stays.
    assert not ctrl.tick(d.time + 1.0, d.qpos[qadr], d.qvel[vadr]).any()
    assert ctrl.status == "succeeded"


def test_bad_joint_names_raise_value_error(wipe):
    with pytest.raises(ValueError, match="imp::host-joints.*panda_joint9"):
        wipe.controller(PANDA[:6] + ["panda_joint9"])
    with pytest.raises(ValueError, match="imp::host-joints"):
        wipe.controller(PANDA[:6])
    with pytest.raises(ValueError, match="twice"):
        wipe.controller(PANDA + ["panda_joint1"])


def test_bad_arrays_raise_value_error_and_latch_the_safe_stop(wipe):
    ctrl = wipe.controller(PANDA)
    q, qd, w = np.array(READY, dtype=float), np.zeros(7), np.zeros(6)
    with pytest.raises(ValueError, match="imp::host-tick.*6 values"):
        ctrl.tick(0.0, q[:6], qd, w)
    assert ctrl.status == "ready"
    ctrl.tick(0.0, q, qd, w)
    assert ctrl.status == "running" and ctrl.phase == "approach"
    with pytest.raises(ValueError, match="NaN"):
        ctrl.tick(0.001, np.where(np.arange(7) == 2, np.nan, q), qd, w)
    tau = ctrl.tick(0.002, q, qd, w)
    assert ctrl.status == "safe-stop" and tau.shape == (7,) and np.isfinite(tau).all()
    assert "NaN" in ctrl.summary()["safety"]["reason"]
    with pytest.raises(ValueError, match="wrench"):
        ctrl.tick(0.003, q, qd, np.zeros(5))
    with pytest.raises(ValueError, match="backwards"):
        ctrl.tick(0.001, q, qd, w)
    with pytest.raises(ValueError):
        ctrl.tick(0.004, q, "not numbers", w)
    # Lists work as well as arrays.
    assert len(ctrl.tick(0.005, list(q), [0.0] * 7, [0.0] * 6)) == 7


def test_a_force_script_ticked_without_a_wrench_stops_safely(wipe):
    ctrl = wipe.controller(PANDA)
    ctrl.tick(0.0, READY, [0.0] * 7)
    assert ctrl.status == "safe-stop"
    assert "imp::no-force-sensor" in ctrl.summary()["safety"]["reason"]


def test_a_controller_stays_on_its_thread(wipe):
    import threading

    ctrl = wipe.controller(PANDA)
    errors = []

    def other():
        try:
            ctrl.tick(0.0, READY, [0.0] * 7)
        except RuntimeError as e:
            errors.append(e)

    t = threading.Thread(target=other)
    t.start()
    t.join()
    assert errors and "thread" in str(errors[0]), errors
    assert ctrl.status == "ready"  # the other thread's tick did nothing


def test_tick_cost_from_python(wipe):
    ctrl = wipe.controller(PANDA)
    q, qd, w = np.array(READY, dtype=float), np.zeros(7), np.zeros(6)
    n = 3000
    ctrl.tick(0.0, q, qd, w)
    start = time.perf_counter()
    for k in range(1, n + 1):
        ctrl.tick(k * 1e-3, q, qd, w)
    us = 1e6 * (time.perf_counter() - start) / n
    print("\nController.tick from Python: %.1f us per call (%d ticks of panda_wipe.imp)" % (us, n))
    assert ctrl.status == "running"
    assert us < 5000


def test_the_docs_python_example_runs():
    text = open(os.path.join(ROOT, "docs", "embedding.md")).read()
    section = text[text.index("## Python"):]
    block = section[section.index("```python\n") + len("```python\n"):]
    block = block[:block.index("```")]
    out = subprocess.run([sys.executable, "-c", block], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    print("\n" + out.stdout)
    assert out.stdout.startswith("succeeded after"), out.stdout
    assert "last phase lift" in out.stdout and "'condition'" in out.stdout, out.stdout
