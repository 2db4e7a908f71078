// M(q) by CRBA and M^-1(q) by computeMinverse (Featherstone, RBDA ch. 6; Carpentier 2018).
#include "exporter.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>

namespace hicgen {

void export_inertia(const ModelSX &model, const Symbols &s, const std::string &outdir) {
  DataSX data(model);
  // CRBA and computeMinverse fill the upper triangle only.
  pinocchio::crba(model, data, s.q_e);
  MatrixSX M = data.M;
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  save(casadi::Function("M", {s.q}, {to_sx(M)}, {"q"}, {"M"}), outdir);

  pinocchio::computeMinverse(model, data, s.q_e);
  MatrixSX Minv = data.Minv;
  Minv.triangularView<Eigen::StrictlyLower>() = Minv.transpose().triangularView<Eigen::StrictlyLower>();
  save(casadi::Function("Minv", {s.q}, {to_sx(Minv)}, {"q"}, {"Minv"}), outdir);
}

}  // namespace hicgen
