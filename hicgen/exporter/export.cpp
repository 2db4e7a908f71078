// hicgen exporter: Pinocchio templated on casadi::SX -> serialized casadi Functions.
//
// usage: hicgen-export [--gravity=gx,gy,gz] URDF OUTDIR FRAME [FRAME ...]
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
// Rounding artefacts of rotations are removed before the cast to SX: a rotation entry (of a joint
// or frame placement, or a joint axis) within ROTATION_SNAP_ULPS units of 1.0 of 0 or +-1 (e.g.
// cos(pi/2) = 6.1e-17 from rpy = 1.5707963267948966, the double nearest pi/2) is set to 0 or +-1.
// Translations are kept exactly as the URDF states them (a real 7.6e-13 m offset stays).
// Exit codes: 0 ok, 2 bad input (message names the file, frame or joint), 3 internal error.
//
// The algorithms live in export_inertia.cpp, export_bias.cpp and export_frames.cpp (one
// translation unit each, compiled in parallel; see build.mk).

#include "exporter.hpp"

#include <pinocchio/parsers/urdf.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>

namespace hicgen {

SX to_sx(const MatrixSX &m) {
  SX out = SX::zeros(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
  return out;
}

void save(const casadi::Function &f, const std::string &outdir) {
  const std::string final_path = outdir + "/" + f.name() + ".casadi";
  const std::string tmp_path = final_path + ".tmp";
  f.save(tmp_path);
  if (std::rename(tmp_path.c_str(), final_path.c_str()) != 0)
    throw std::runtime_error("cannot rename " + tmp_path + " to " + final_path);
}

}  // namespace hicgen

namespace {

using namespace hicgen;
using ModelD = pinocchio::Model;

constexpr double ROTATION_SNAP_ULPS = 4.0;

// A rotation entry within a few ulps of 1.0 of 0 or +-1 is that value (rounding of cos/sin at multiples of pi/2).
double snap_rotation_entry(double x) {
  const double tol = ROTATION_SNAP_ULPS * std::numeric_limits<double>::epsilon();
  for (const double exact : {0.0, 1.0, -1.0})
    if (std::fabs(x - exact) <= tol) return exact;
  return x;
}

void snap_rotation(pinocchio::SE3 &M) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M.rotation()(i, j) = snap_rotation_entry(M.rotation()(i, j));
}

template <typename Axis>
void snap_axis(Axis &axis) {
  for (int i = 0; i < 3; ++i) axis[i] = snap_rotation_entry(axis[i]);
}

// The parsed joint as a joint of the chain collection; anything else is not a 1-DoF chain joint.
ModelChainD::JointModel chain_joint(const ModelD &model, pinocchio::JointIndex i, const std::string &urdf) {
  using J = ModelChainD::JointModel;
  const auto &jm = model.joints[i].toVariant();
  if (boost::get<pinocchio::JointModelRX>(&jm)) return J(pinocchio::JointModelRX());
  if (boost::get<pinocchio::JointModelRY>(&jm)) return J(pinocchio::JointModelRY());
  if (boost::get<pinocchio::JointModelRZ>(&jm)) return J(pinocchio::JointModelRZ());
  if (boost::get<pinocchio::JointModelPX>(&jm)) return J(pinocchio::JointModelPX());
  if (boost::get<pinocchio::JointModelPY>(&jm)) return J(pinocchio::JointModelPY());
  if (boost::get<pinocchio::JointModelPZ>(&jm)) return J(pinocchio::JointModelPZ());
  if (const auto *r = boost::get<pinocchio::JointModelRevoluteUnaligned>(&jm)) {
    Eigen::Vector3d axis = r->axis;
    snap_axis(axis);
    return J(pinocchio::JointModelRevoluteUnaligned(axis));
  }
  if (const auto *p = boost::get<pinocchio::JointModelPrismaticUnaligned>(&jm)) {
    Eigen::Vector3d axis = p->axis;
    snap_axis(axis);
    return J(pinocchio::JointModelPrismaticUnaligned(axis));
  }
  throw BadInput(urdf + ": joint '" + model.names[i] + "' is a " + model.joints[i].shortname() +
                 "; hicgen supports serial chains of revolute/prismatic joints with nq == nv == 1");
}

// The parsed model, rotation artefacts snapped, in the chain joint collection (same joints, frames, ids).
ModelChainD chain_model(const ModelD &model, const std::string &urdf) {
  ModelChainD out;
  out.name = model.name;
  out.gravity = model.gravity;
  for (pinocchio::JointIndex i = 1; i < (pinocchio::JointIndex)model.njoints; ++i) {
    pinocchio::SE3 placement = model.jointPlacements[i];
    snap_rotation(placement);
    const auto id = out.addJoint(model.parents[i], chain_joint(model, i, urdf), placement, model.names[i]);
    out.inertias[id] = model.inertias[i];
  }
  for (std::size_t k = 1; k < model.frames.size(); ++k) {
    auto frame = model.frames[k];
    snap_rotation(frame.placement);
    out.addFrame(pinocchio::FrameTpl<double, 0>(frame.name, frame.parentJoint, frame.parentFrame, frame.placement,
                                                frame.type, frame.inertia),
                 false);  // the joint inertias above already hold every body's inertia
  }
  return out;
}

ModelChainD load_model(const std::string &urdf) {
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
  return chain_model(model, urdf);
}

}  // namespace

int main(int argc, char **argv) {
  // optional first argument --gravity=gx,gy,gz: gravity in base axes (a wall or ceiling mount)
  bool have_gravity = false;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  if (argc > 1 && std::string(argv[1]).rfind("--gravity=", 0) == 0) {
    if (std::sscanf(argv[1] + 10, "%lf,%lf,%lf", &gravity[0], &gravity[1], &gravity[2]) != 3) {
      std::cerr << "hicgen-export: error: --gravity=gx,gy,gz expected, got " << argv[1] << "\n";
      return 2;
    }
    have_gravity = true;
    ++argv;
    --argc;
  }
  if (argc < 4) {
    std::cerr << "usage: " << argv[0] << " [--gravity=gx,gy,gz] URDF OUTDIR FRAME [FRAME ...]\n";
    return 2;
  }
  const std::string urdf = argv[1];
  const std::string outdir = argv[2];
  const std::vector<std::string> frames(argv + 3, argv + argc);
  try {
    ModelChainD model_d = load_model(urdf);
    if (have_gravity) model_d.gravity.linear(gravity);
    for (const auto &name : frames)
      if (!model_d.existFrame(name)) throw BadInput(urdf + ": frame '" + name + "' not found in the model");

    const ModelSX model = model_d.cast<SX>();
    const int nv = model.nv;
    Symbols s;
    s.q = SX::sym("q", nv);
    s.v = SX::sym("v", nv);
    s.q_e = VectorSX(nv);
    s.v_e = VectorSX(nv);
    for (int i = 0; i < nv; ++i) {
      s.q_e[i] = s.q(i);
      s.v_e[i] = s.v(i);
    }
    s.zero_e = VectorSX::Zero(nv);

    export_inertia(model, s, outdir);
    export_bias(model, s, outdir);
    export_frames(model, s, frames, outdir);
  } catch (const BadInput &e) {
    std::cerr << "hicgen-export: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception &e) {
    std::cerr << "hicgen-export: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
