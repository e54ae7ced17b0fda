// Times Pinocchio's C++ API on bench (a): FK + frame Jacobian (LOCAL_WORLD_ALIGNED) + mass
// matrix for a 7-DOF Baxter arm. Built and run by pinocchio_bench.py --cpp, which loads the
// arm with Pinocchio's Python URDF parser and writes the model as text (the wheel ships no
// urdfdom headers for the C++ parser): argv[1] is that file.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody.hpp>

#include <fstream>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>

static double best_ns(const std::function<void()> &f, long n) {
  double best = 1e300;
  for (int r = 0; r < 7; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n; ++i) f();
    auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / n);
  }
  return best;
}

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MODEL.txt\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1]);
  auto se3 = [&in]() {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> R(r, c);
    in >> t[0] >> t[1] >> t[2];
    return pinocchio::SE3(R, t);
  };
  pinocchio::Model model;
  int nj = 0;
  in >> nj;
  for (int i = 0; i < nj; ++i) {
    std::string name;
    int parent = 0;
    Eigen::Vector3d axis;
    in >> name >> parent >> axis[0] >> axis[1] >> axis[2];
    pinocchio::SE3 placement = se3();
    double mass;
    Eigen::Vector3d com;
    Eigen::Matrix3d I;
    in >> mass >> com[0] >> com[1] >> com[2];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in >> I(r, c);
    pinocchio::JointIndex id;
    if (axis.isApprox(Eigen::Vector3d::UnitZ()))
      id = model.addJoint(parent, pinocchio::JointModelRZ(), placement, name);
    else
      id = model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), placement, name);
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, com, I), pinocchio::SE3::Identity());
  }
  int frame_parent = 0;
  in >> frame_parent;
  pinocchio::SE3 frame_placement = se3();
  const auto fid = model.addFrame(pinocchio::Frame("left_hand", frame_parent, frame_placement, pinocchio::BODY));
  Eigen::VectorXd q(model.nq);
  for (int i = 0; i < model.nq; ++i) in >> q[i];
  if (!in) {
    std::fprintf(stderr, "bad model file\n");
    return 2;
  }
  pinocchio::Data data(model);
  pinocchio::Data::Matrix6x J = pinocchio::Data::Matrix6x::Zero(6, model.nv);
  const long n = 200000;
  // As Pinocchio's own benchmarks do: joint Jacobians (includes FK), one frame, CRBA.
  double separate = best_ns([&] {
    pinocchio::computeJointJacobians(model, data, q);
    pinocchio::updateFramePlacement(model, data, fid);
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
  }, n);
  // Cheapest: CRBA in the WORLD convention also fills the joint Jacobians data.J and oMi.
  double fused = best_ns([&] {
    pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
    pinocchio::updateFramePlacement(model, data, fid);
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
  }, n);
  double fk = best_ns([&] { pinocchio::forwardKinematics(model, data, q); }, n);
  double crba = best_ns([&] { pinocchio::crba(model, data, q, pinocchio::Convention::WORLD); }, n);
  // Results for the Python side to check that this model is the same one.
  pinocchio::computeJointJacobians(model, data, q);
  pinocchio::updateFramePlacement(model, data, fid);
  J.setZero();
  pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
  pinocchio::crba(model, data, q, pinocchio::Convention::WORLD);
  std::printf("{\"cpp_tick_ns\": %.1f, \"cpp_tick_fused_ns\": %.1f, \"cpp_fk_ns\": %.1f, "
              "\"cpp_crba_world_ns\": %.1f, \"cpp_nv\": %d, \"check_m00\": %.17g, "
              "\"check_j10\": %.17g}\n",
              separate, fused, fk, crba, (int)model.nv, data.M(0, 0), J(1, 0));
  return 0;
}
