// hicgen exporter: declarations shared by its translation units (export.cpp is the entry point).
//
// The symbolic model uses a joint collection with only the joints of a serial chain of 1-DoF
// joints (revolute and prismatic, axis-aligned or not): Pinocchio's algorithms are instantiated
// for these 8 joint types instead of the default collection's 25, which is most of the compile cost.
#pragma once

// Pinocchio's model and data code asks the joint variant for JointModelMimic with boost::get, which is
// a compile-time error for a variant without it unless get is relaxed (then it returns NULL, as meant).
#define BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT

#include <pinocchio/autodiff/casadi.hpp>

#include <pinocchio/multibody.hpp>

#include <casadi/casadi.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace hicgen {

// The joints a hicgen chain may have (nq == nv == 1 each); export.cpp converts the parsed model.
template <typename _Scalar, int _Options>
struct ChainJointCollectionTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;

  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pinocchio::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pinocchio::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelRevoluteUnaligned, JointModelPX,
                         JointModelPY, JointModelPZ, JointModelPrismaticUnaligned>
      JointModelVariant;

  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef pinocchio::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef pinocchio::JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataRevoluteUnaligned, JointDataPX,
                         JointDataPY, JointDataPZ, JointDataPrismaticUnaligned>
      JointDataVariant;
};

using SX = casadi::SX;
using ModelChainD = pinocchio::ModelTpl<double, 0, ChainJointCollectionTpl>;
using ModelSX = pinocchio::ModelTpl<SX, 0, ChainJointCollectionTpl>;
using DataSX = pinocchio::DataTpl<SX, 0, ChainJointCollectionTpl>;
using VectorSX = Eigen::Matrix<SX, Eigen::Dynamic, 1>;
using MatrixSX = Eigen::Matrix<SX, Eigen::Dynamic, Eigen::Dynamic>;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The symbols every primitive is a function of, as casadi column vectors and as Eigen vectors.
struct Symbols {
  SX q, v;
  VectorSX q_e, v_e, zero_e;
};

SX to_sx(const MatrixSX &m);
// Writes OUTDIR/<name>.casadi through a temporary file renamed into place.
void save(const casadi::Function &f, const std::string &outdir);

// One translation unit each (built in parallel):
void export_inertia(const ModelSX &model, const Symbols &s, const std::string &outdir);     // M, Minv
void export_bias(const ModelSX &model, const Symbols &s, const std::string &outdir);        // C_qdot, g
void export_frames(const ModelSX &model, const Symbols &s, const std::vector<std::string> &frames,
                   const std::string &outdir);                                               // pose_, J_, Jdot_qdot_

}  // namespace hicgen
