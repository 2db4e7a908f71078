// Frame kinematics: pose, Jacobian (LOCAL_WORLD_ALIGNED) and drift (classical acceleration at qddot = 0).
#include "exporter.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

namespace hicgen {

void export_frames(const ModelSX &model, const Symbols &s, const std::vector<std::string> &frames,
                   const std::string &outdir) {
  DataSX data(model);
  const int nv = model.nv;
  // One forward pass with (q, v, a = 0) serves pose, Jacobian and drift.
  pinocchio::forwardKinematics(model, data, s.q_e, s.v_e, s.zero_e);
  pinocchio::updateFramePlacements(model, data);
  pinocchio::computeJointJacobians(model, data, s.q_e);
  for (const auto &name : frames) {
    const auto id = model.getFrameId(name);
    const auto &oMf = data.oMf[id];
    save(casadi::Function("pose_" + name, {s.q}, {to_sx(oMf.translation()), to_sx(oMf.rotation())}, {"q"},
                          {"p", "R"}),
         outdir);

    MatrixSX J = MatrixSX::Zero(6, nv);
    pinocchio::getFrameJacobian(model, data, id, pinocchio::LOCAL_WORLD_ALIGNED, J);
    save(casadi::Function("J_" + name, {s.q}, {to_sx(J)}, {"q"}, {"J"}), outdir);

    const auto acc = pinocchio::getFrameClassicalAcceleration(model, data, id, pinocchio::LOCAL_WORLD_ALIGNED);
    save(casadi::Function("Jdot_qdot_" + name, {s.q, s.v}, {to_sx(acc.toVector())}, {"q", "v"}, {"Jdot_qdot"}),
         outdir);
  }
}

}  // namespace hicgen
