// hicgen exporter: Pinocchio templated on casadi::SX -> serialized casadi Functions.
//
// usage: hicgen-export URDF OUTDIR FRAME [FRAME ...]
//
// Writes into OUTDIR, each through a temporary file renamed into place:
//   M.casadi            q      -> M(q)          joint-space inertia (CRBA, symmetrized)
//   Minv.casadi         q      -> M^-1(q)       computeMinverse (symmetrized)
//   C_qdot.casadi       q, v   -> C(q,v) v      RNEA with zero gravity and zero acceleration
//   g.casadi            q      -> g(q)          computeGeneralizedGravity
//   pose_<F>.casadi     q      -> p (3), R (3x3) of frame F in the root (base) frame
//   J_<F>.casadi        q      -> J (6 x nv), LOCAL_WORLD_ALIGNED, rows [v; w]
//   Jdot_qdot_<F>.casadi q, v  -> Jdot v (6), classical acceleration of F with a = 0, LWA
//
// Placement constants within 1e-12 of 0 or +-1 are snapped before the cast to SX: an exact
// change of at most 1e-12 that removes numerical noise (e.g. cos(pi) = -1 + 1e-16) from the graphs.
// Exit codes: 0 ok, 2 bad input (message names the file or frame), 3 internal error.

#include <pinocchio/autodiff/casadi.hpp>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <casadi/casadi.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using SX = casadi::SX;
using ModelD = pinocchio::Model;
using ModelSX = pinocchio::ModelTpl<SX>;
using DataSX = pinocchio::DataTpl<SX>;
using VectorSX = Eigen::Matrix<SX, Eigen::Dynamic, 1>;
using MatrixSX = Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic>;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double snap(double x) {
  const double tol = 1e-12;
  if (std::fabs(x) < tol) return 0.0;
  if (std::fabs(x - 1.0) < tol) return 1.0;
  if (std::fabs(x + 1.0) < tol) return -1.0;
  return x;
}

void snap_placement(pinocchio::SE3 &M) {
  for (int i = 0; i < 3; ++i) {
    M.translation()[i] = snap(M.translation()[i]);
    for (int j = 0; j < 3; ++j) M.rotation()(i, j) = snap(M.rotation()(i, j));
  }
}

template <typename Derived>
SX to_sx(const Eigen::MatrixBase<Derived> &m) {
  SX out = SX::zeros(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
  return out;
}

VectorSX to_eigen(const SX &v) {
  VectorSX out(v.size1());
  for (casadi_int i = 0; i < v.size1(); ++i) out[i] = v(i);
  return out;
}

void save(const casadi::Function &f, const std::string &outdir) {
  const std::string final_path = outdir + "/" + f.name() + ".casadi";
  const std::string tmp_path = final_path + ".tmp";
  f.save(tmp_path);
  if (std::rename(tmp_path.c_str(), final_path.c_str()) != 0)
    throw std::runtime_error("cannot rename " + tmp_path + " to " + final_path);
}

ModelD load_model(const std::string &urdf) {
  {
    std::ifstream probe(urdf);
    if (!probe) throw BadInput(urdf + ": URDF file not found or not readable");
  }
  ModelD model;
  try {
    pinocchio::urdf::buildModel(urdf, model);
  } catch (const std::exception &e) {
    throw BadInput(urdf + ": not a valid URDF: " + e.what());
  }
  if (model.nq != model.nv)
    throw BadInput(urdf + ": hicgen supports serial chains of revolute/prismatic joints (nq == nv); got nq = " +
                   std::to_string(model.nq) + ", nv = " + std::to_string(model.nv));
  if (model.nv == 0) throw BadInput(urdf + ": the model has no moving joint");
  for (auto &M : model.jointPlacements) snap_placement(M);
  for (auto &frame : model.frames) snap_placement(frame.placement);
  return model;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 4) {
    std::cerr << "usage: " << argv[0] << " URDF OUTDIR FRAME [FRAME ...]\n";
    return 2;
  }
  const std::string urdf = argv[1];
  const std::string outdir = argv[2];
  const std::vector<std::string> frames(argv + 3, argv + argc);
  try {
    ModelD model_d = load_model(urdf);
    std::vector<pinocchio::FrameIndex> frame_ids;
    for (const auto &name : frames) {
      if (!model_d.existFrame(name))
        throw BadInput(urdf + ": frame '" + name + "' not found in the model");
      frame_ids.push_back(model_d.getFrameId(name));
    }

    const ModelSX model = model_d.cast<SX>();
    DataSX data(model);
    ModelSX model_nograv = model;
    model_nograv.gravity.setZero();
    DataSX data_nograv(model_nograv);

    const int nv = model.nv;
    const SX q = SX::sym("q", nv);
    const SX v = SX::sym("v", nv);
    const VectorSX q_e = to_eigen(q);
    const VectorSX v_e = to_eigen(v);
    const VectorSX zero_e = VectorSX::Zero(nv);

    // M(q): CRBA fills the upper triangle only.
    pinocchio::crba(model, data, q_e);
    MatrixSX M = data.M;
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    save(casadi::Function("M", {q}, {to_sx(M)}, {"q"}, {"M"}), outdir);

    pinocchio::computeMinverse(model, data, q_e);
    MatrixSX Minv = data.Minv;
    Minv.triangularView<Eigen::StrictlyLower>() = Minv.transpose().triangularView<Eigen::StrictlyLower>();
    save(casadi::Function("Minv", {q}, {to_sx(Minv)}, {"q"}, {"Minv"}), outdir);

    const VectorSX C_qdot = pinocchio::rnea(model_nograv, data_nograv, q_e, v_e, zero_e);
    save(casadi::Function("C_qdot", {q, v}, {to_sx(C_qdot)}, {"q", "v"}, {"C_qdot"}), outdir);

    const VectorSX g = pinocchio::computeGeneralizedGravity(model, data, q_e);
    save(casadi::Function("g", {q}, {to_sx(g)}, {"q"}, {"g"}), outdir);

    // Frame kinematics: one forward pass with (q, v, a = 0) serves pose, Jacobian and drift.
    pinocchio::forwardKinematics(model, data, q_e, v_e, zero_e);
    pinocchio::updateFramePlacements(model, data);
    pinocchio::computeJointJacobians(model, data, q_e);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const auto id = frame_ids[k];
      const std::string &name = frames[k];
      const auto &oMf = data.oMf[id];
      save(casadi::Function("pose_" + name, {q}, {to_sx(oMf.translation()), to_sx(oMf.rotation())}, {"q"},
                            {"p", "R"}),
           outdir);

      MatrixSX J = MatrixSX::Zero(6, nv);
      pinocchio::getFrameJacobian(model, data, id, pinocchio::LOCAL_WORLD_ALIGNED, J);
      save(casadi::Function("J_" + name, {q}, {to_sx(J)}, {"q"}, {"J"}), outdir);

      const auto acc = pinocchio::getFrameClassicalAcceleration(model, data, id, pinocchio::LOCAL_WORLD_ALIGNED);
      save(casadi::Function("Jdot_qdot_" + name, {q, v}, {to_sx(acc.toVector())}, {"q", "v"}, {"Jdot_qdot"}),
           outdir);
    }
  } catch (const BadInput &e) {
    std::cerr << "hicgen-export: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception &e) {
    std::cerr << "hicgen-export: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
