// A C++ host that runs an imp script in-process on a MuJoCo Franka Panda: MuJoCo integrates at
// the script's 1 kHz, imp computes the torques through libimp's C ABI, and MuJoCo's contact
// force on the tool is the wrist force/torque sensor. The host cancels gravity itself (MuJoCo's
// bias forces), as a Franka's torque interface does.
//
//   mujoco_panda MODEL.xml SCRIPT.imp OUT_DIR [URDF]
//
// MODEL.xml is the Panda with a table and a tool sphere (examples/embed/panda_mjcf.py makes it
// from the URDF); URDF, if given, overrides the script's robot file (as `imp run --urdf`).
// OUT_DIR receives trace.csv (drained from imp's trace ring), summary.json and host.json (what
// the host measured). The exit code is 0 when the task succeeded.

#include <imp.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace {

// The robot starts at franka_ros's ready pose (the script's `start`).
const double kReady[7] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};

// The wrist sensor's first-order low-pass time constant, as a force/torque sensor filters its
// reading. MuJoCo's contact between the rigid tool sphere and the table chatters at this
// stiffness: it is made one step in four to six, with impulses of about 70 N, so the raw
// reading is an impulse train whose time average is the force actually held.
const double kSensorTau = 0.005;

struct Tool {
  int geom = -1;
  double radius = 0;
  int table = -1;
  double table_top = 0;
};

// The world's force on the tool sphere and its torque about the sphere's centre, world frame
// (the Panda's base frame is the world's), from MuJoCo's solved contact forces.
void tool_wrench(const mjModel* m, const mjData* d, const Tool& tool, double w[6]) {
  for (int i = 0; i < 6; ++i) w[i] = 0;
  const mjtNum* centre = d->geom_xpos + 3 * tool.geom;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.geom[0] != tool.geom && c.geom[1] != tool.geom) continue;
    mjtNum f6[6];
    mj_contactForce(m, d, i, f6);
    // The contact frame's rows are its axes in world coordinates; the force acts from geom[0]
    // on geom[1].
    mjtNum f[3];
    mju_mulMatTVec(f, c.frame, f6, 3, 3);
    if (c.geom[0] == tool.geom) mju_scl3(f, f, -1);
    mjtNum r[3], tq[3];
    mju_sub3(r, c.pos, centre);
    mju_cross(tq, r, f);
    for (int k = 0; k < 3; ++k) {
      w[k] += f[k];
      w[3 + k] += tq[k];
    }
  }
}

bool drain(ImpController* ctrl, std::ofstream& trace, std::vector<char>& buf) {
  size_t written = 0;
  do {
    if (imp_controller_drain_trace(ctrl, buf.data(), buf.size(), &written) != IMP_OK) {
      std::fprintf(stderr, "drain: %s\n", imp_last_error());
      return false;
    }
    trace.write(buf.data(), static_cast<std::streamsize>(written));
  } while (written > 0);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: mujoco_panda MODEL.xml SCRIPT.imp OUT_DIR [URDF]\n");
    return 2;
  }
  const std::string out_dir = argv[3];
  char error[1000] = "";
  mjModel* m = mj_loadXML(argv[1], nullptr, error, sizeof error);
  if (!m) {
    std::fprintf(stderr, "mujoco: %s\n", error);
    return 2;
  }
  mjData* d = mj_makeData(m);

  // Load the script; on failure the diagnostics are in imp_last_error().
  ImpOptions* opts = imp_options_new();
  if (argc > 4) imp_options_set_urdf(opts, argv[4]);
  ImpProgram* program = nullptr;
  if (imp_program_load(argv[2], opts, &program) != IMP_OK) {
    std::fprintf(stderr, "%s\n", imp_last_error());
    return 2;
  }
  imp_options_free(opts);

  // The host's joints are the arm's, MuJoCo's hinge joints in MuJoCo's order (the fingers, one
  // a mimic of the other, are left to the bias compensation).
  std::vector<const char*> names;
  std::vector<int> qadr, vadr;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE) continue;
    names.push_back(mj_id2name(m, mjOBJ_JOINT, j));
    qadr.push_back(m->jnt_qposadr[j]);
    vadr.push_back(m->jnt_dofadr[j]);
  }
  const size_t n = names.size();
  ImpController* ctrl = nullptr;
  if (imp_controller_new(program, names.data(), n, &ctrl) != IMP_OK) {
    std::fprintf(stderr, "%s\n", imp_last_error());
    return 2;
  }
  for (int i = 0; i < 7 && i < static_cast<int>(n); ++i) d->qpos[qadr[i]] = kReady[i];
  mj_forward(m, d);

  Tool tool;
  tool.geom = mj_name2id(m, mjOBJ_GEOM, "tool");
  tool.table = mj_name2id(m, mjOBJ_GEOM, "table");
  if (tool.geom < 0 || tool.table < 0) {
    std::fprintf(stderr, "the model needs geoms `tool` and `table`\n");
    return 2;
  }
  tool.radius = m->geom_size[3 * tool.geom];
  tool.table_top = d->geom_xpos[3 * tool.table + 2] + m->geom_size[3 * tool.table + 2];

  std::vector<double> q(n), qd(n), tau(n);
  for (size_t i = 0; i < n; ++i) q[i] = d->qpos[qadr[i]];
  if (imp_controller_start(ctrl, d->time, q.data(), n) != IMP_OK) {
    std::fprintf(stderr, "%s\n", imp_last_error());
    return 2;
  }

  std::ofstream trace(out_dir + "/trace.csv");
  std::vector<char> buf(1 << 16);
  double wrench[6] = {0, 0, 0, 0, 0, 0}, raw[6];
  const double alpha = m->opt.timestep / (kSensorTau + m->opt.timestep);
  double min_clearance = INFINITY, wipe_force_sum = 0, tick_s_max = 0, tick_s_sum = 0;
  long wipe_ticks = 0, ticks = 0;
  ImpStatus status = IMP_RUNNING;
  int phase = 0;
  while (status == IMP_RUNNING || status == IMP_SAFE_STOP) {
    // State k: kinematics, contacts and bias forces; the wrench is the last step's.
    mj_step1(m, d);
    for (size_t i = 0; i < n; ++i) {
      q[i] = d->qpos[qadr[i]];
      qd[i] = d->qvel[vadr[i]];
    }
    auto t0 = std::chrono::steady_clock::now();
    status = imp_controller_tick(ctrl, d->time, q.data(), qd.data(), n, wrench, 1, tau.data(),
                                 &phase);
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (status < 0) {
      std::fprintf(stderr, "tick at t = %.3f s: %s\n", d->time, imp_last_error());
      return 1;
    }
    tick_s_sum += dt;
    tick_s_max = dt > tick_s_max ? dt : tick_s_max;
    ++ticks;
    // The torque interface: imp's torques plus the robot's own gravity (and Coriolis) terms.
    mju_zero(d->qfrc_applied, m->nv);
    for (size_t i = 0; i < n; ++i) d->qfrc_applied[vadr[i]] = tau[i] + d->qfrc_bias[vadr[i]];
    mj_step2(m, d);
    tool_wrench(m, d, tool, raw);
    for (int k = 0; k < 6; ++k) wrench[k] += alpha * (raw[k] - wrench[k]);
    double bottom = d->geom_xpos[3 * tool.geom + 2] - tool.radius;
    if (bottom - tool.table_top < min_clearance) min_clearance = bottom - tool.table_top;
    const char* name = imp_controller_phase_name(ctrl, phase);
    if (status == IMP_RUNNING && name && std::string(name) == "wipe") {
      wipe_force_sum += raw[2];  // the force held: the unfiltered contact force's mean
      ++wipe_ticks;
    }
    if (ticks % 100 == 0 && !drain(ctrl, trace, buf)) return 1;
  }
  if (!drain(ctrl, trace, buf)) return 1;

  char* summary = nullptr;
  if (imp_controller_summary_json(ctrl, &summary) != IMP_OK) {
    std::fprintf(stderr, "%s\n", imp_last_error());
    return 1;
  }
  std::ofstream(out_dir + "/summary.json") << summary;
  imp_string_free(summary);
  const char* outcome = status == IMP_SUCCEEDED ? "succeeded"
                        : status == IMP_FAILED  ? "failed"
                                                : "stopped";
  std::ofstream host(out_dir + "/host.json");
  host << "{\"status\": \"" << outcome << "\", \"ticks\": " << ticks
       << ", \"sim_time_s\": " << d->time << ", \"min_clearance_m\": " << min_clearance
       << ", \"wipe_force_mean_n\": " << (wipe_ticks ? wipe_force_sum / wipe_ticks : 0.0)
       << ", \"tick_us_mean\": " << 1e6 * tick_s_sum / ticks
       << ", \"tick_us_max\": " << 1e6 * tick_s_max
       << ", \"trace_dropped\": " << imp_controller_trace_dropped(ctrl) << "}\n";
  std::printf("%s after %ld ticks (%.3f s)\n", outcome, ticks, d->time);
  imp_controller_free(ctrl);
  imp_program_free(program);
  mj_deleteData(d);
  mj_deleteModel(m);
  return status == IMP_SUCCEEDED ? 0 : 1;
}
