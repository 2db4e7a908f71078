// C(q, v) v by RNEA with zero gravity and zero acceleration, g(q) by computeGeneralizedGravity.
#include "exporter.hpp"

#include <pinocchio/algorithm/rnea.hpp>

namespace hicgen {

void export_bias(const ModelSX &model, const Symbols &s, const std::string &outdir) {
  ModelSX model_nograv = model;
  model_nograv.gravity.setZero();
  DataSX data_nograv(model_nograv);
  const VectorSX C_qdot = pinocchio::rnea(model_nograv, data_nograv, s.q_e, s.v_e, s.zero_e);
  save(casadi::Function("C_qdot", {s.q, s.v}, {to_sx(C_qdot)}, {"q", "v"}, {"C_qdot"}), outdir);

  DataSX data(model);
  const VectorSX g = pinocchio::computeGeneralizedGravity(model, data, s.q_e);
  save(casadi::Function("g", {s.q}, {to_sx(g)}, {"q"}, {"g"}), outdir);
}

}  // namespace hicgen
