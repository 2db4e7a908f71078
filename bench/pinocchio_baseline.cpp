// Pinocchio C++ (double) baselines of the hicgen law (docs/law.md), for `make bench`.
//
// Built once into build/bench/libpinbaseline.so (-O3, the exporter's include dirs and defines,
// -DNDEBUG) and loaded by bench/harness.c, which times them in the same loop as the generated code
// and checks their outputs against it. Every entry point takes casadi's calling convention
// (arg[i] = inputs of <robot>_hic_tau / <robot>_approach_tau in order, res[i] = outputs), so the
// harness feeds every candidate the same buffers. hic_tau's inputs (hicgen/symbolic/derivation.py
// hic_inputs): q, qd, w_S, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f (arg[0..12]), then the
// null-space task's inputs (elbow: null_k_z, null_k_att, null_k_d, null_z_offset, null_phi_des;
// posture: null_q, null_K, null_D), then pivot_bound, mu_fallback, cos_min.
// Damping (docs/law.md): the unpivoted LDL^T of J_S B^-1 J_S^T raises each pivot under pivot_bound
// to at least mu_fallback as it factors, i.e. it factors J_S B^-1 J_S^T + E, E diagonal on the short pivots.
// Here the fast LLT runs first and the raised factorization only when a pivot is short (a branch:
// C++ may branch; the generated graph evaluates its one factorization with selects).
//
//   pinb_hic_best      the best straightforward implementation: crba (WORLD: M and the joint
//                      Jacobians in one pass) + forwardKinematics(q, qd, 0) + rnea for C qd, frame
//                      Jacobians, classical acceleration; the generated code's structure
//                      (J_A = A J_S, one LLT of B, one LLT of J_S B^-1 J_S^T [+ E]).
//   pinb_hic_delassus  Pinocchio's O(n) path: Lambda_S^-1 from computeDelassusMatrix (the OSIM
//                      recursion on articulated inertias, 6D constraint at S; no CRBA, no 7x7
//                      factorization), B^-1 gamma_0 by ABA; the rest as pinb_hic_best.
//   pinb_hic_literal   the seed's formulas as written: computeMinverse, nonLinearEffects - G,
//                      J_A = blkdiag(I, T^-1) ws_J_E, explicit 6x6 inverses of Lambda_S^-1 and
//                      Lambda_A^-1, Jbar_S and the 7x7 null projector.
//   pinb_approach_rnea tau = rnea(q, qd, a) (one O(n) pass; the best way to do this law).
//   pinb_approach_crba tau = C qd + B a with crba + rnea(q, qd, 0) (the generated code's algorithm).
//
// Models (docs/law.md, "The payload is environment"): the HIC law's B = M and C qd are those of the
// arm up to the sensor frame S (ARM_URDF = hicgen.robot.Robot.arm_urdf_text: the imported URDF without
// the inertias of the S link and its descendants; run.py writes it to build/bench/<robot>/arm.urdf),
// its G the whole robot's (Robot.urdf_text); the approach law uses the whole robot's B, C and G. Kinematics (frames, Jacobians, drift)
// are the same in both models; the HIC baselines take them from the arm model.
// Gravity: left out iff gravity_in_law == 0 (robot.gravity_compensated_by_robot), via copies of the
// models with zero gravity for the RNEA passes; when it is in, the HIC law adds G of the whole robot.

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/delassus.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

namespace {

constexpr int NV = 7;  // 7-DoF arms (LWR4+, Panda); pinb_create refuses another model
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using V6 = Eigen::Matrix<double, 6, 1>;
using M6 = Eigen::Matrix<double, 6, 6>;
using V7 = Eigen::Matrix<double, NV, 1>;
using M7 = Eigen::Matrix<double, NV, NV>;
using J6 = Eigen::Matrix<double, 6, NV>;
using Map7 = Eigen::Map<const V7>;
using Map6 = Eigen::Map<const V6>;
using Map3 = Eigen::Map<const V3>;
const auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;

struct Ctx {
  pinocchio::Model model, model_h;  // the whole robot (approach law, G); model_h: for h = C qd [+ G]
  pinocchio::Model arm, arm_h;      // the arm up to S (HIC law: B, C qd, kinematics); arm_h: zero gravity
  pinocchio::Data data, arm_data;
  pinocchio::FrameIndex S, E, L4 = 0, L5 = 0;
  bool elbow;      // null-space task: elbow (L4 altitude, L5 angle) or posture (joint centring)
  int i_null;      // arg index of the first null-space input (13)
  int i_pivot;     // arg index of pivot_bound; mu_fallback, cos_min follow
  M3 ws_R_b;
  V3 b_p_ws;
  bool gravity_in_law;
  V7 zero = V7::Zero();
  pinocchio::Data delassus_data;  // OSIM and ABA passes of pinb_hic_delassus
  std::vector<pinocchio::RigidConstraintModel> contact;  // 6D constraint at S (LOCAL: S axes)
  std::vector<pinocchio::RigidConstraintData> contact_data;
};

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Euler ZYX from R (docs/law.md), cos(theta) = sqrt(R00^2 + R10^2) >= 0.
V3 zyx(const M3 &R, double &cos_theta) {
  cos_theta = std::sqrt(R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0));
  return V3(std::atan2(R(1, 0), R(0, 0)), std::atan2(-R(2, 0), cos_theta), std::atan2(R(2, 1), R(2, 2)));
}

// T, T^-1, T_dot with cos(theta) -> c_bar = max(cos(theta), cos_min).
struct Rates {
  double sp, cp, st, cb;
  Rates(const V3 &Phi, double cos_theta, double cos_min)
      : sp(std::sin(Phi[0])), cp(std::cos(Phi[0])), st(std::sin(Phi[1])), cb(std::fmax(cos_theta, cos_min)) {}
  M3 T() const { return (M3() << 0, -sp, cp * cb, 0, cp, sp * cb, 1, 0, -st).finished(); }
  M3 Tinv() const {
    return (M3() << cp * st / cb, sp * st / cb, 1, -sp, cp, 0, cp / cb, sp / cb, 0).finished();
  }
  M3 Tdot(const V3 &Pd) const {
    return (M3() << 0, -cp * Pd[0], -sp * Pd[0] * cb - cp * st * Pd[1], 0, -sp * Pd[0],
            cp * Pd[0] * cb - sp * st * Pd[1], 0, 0, -cb * Pd[1])
        .finished();
  }
};

M3 skew(const V3 &r) { return (M3() << 0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0).finished(); }

// Outer loop (HIC): a_cmd from x, xd, ws_F and the references (docs/law.md).
V6 outer_loop(const double *const *arg, const V6 &x, const V6 &xd, const V3 &ws_F) {
  Map6 x_des(arg[3]), xd_des(arg[4]), xdd_des(arg[5]), K(arg[8]), D(arg[9]);
  Map3 F_des(arg[6]), s(arg[7]), c(arg[10]), K_f(arg[11]), B_f(arg[12]);
  V6 e = x_des - x;
  for (int i = 3; i < 6; ++i) e[i] = wrap(e[i]);
  V6 a_pos = xdd_des + D.cwiseProduct(xd_des - xd) + K.cwiseProduct(e);
  a_pos.head<3>() -= c.cwiseProduct(ws_F);
  V3 a_force = -B_f.cwiseProduct(xd.head<3>()) + K_f.cwiseProduct(F_des - ws_F);
  V6 a = a_pos;
  for (int i = 0; i < 3; ++i) a[i] = (1.0 - s[i]) * a_pos[i] + s[i] * a_force[i];
  return a;
}

// Null space (docs/law.md). elbow: gamma_0 = J_im^T (diag(0,0,k_z,0,0,k_att) e_im - k_d J_im qd), inputs
// null_k_z, null_k_att, null_k_d, null_z_offset, null_phi_des; returns cos(theta_L5).
// posture: gamma_0 = B a_null with a_null = null_K (null_q - q) - null_D qd; returns 1 and a_null
// (B^-1 gamma_0 = a_null: the baselines use it instead of a solve).
double null_space(Ctx &c, const double *const *arg, const M7 &B, const V3 &b_p_E, V7 &gamma_0, V7 &a_null) {
  const int i = c.i_null;
  if (!c.elbow) {
    Map7 q(arg[0]), qd(arg[1]), q_null(arg[i]), K_null(arg[i + 1]), D_null(arg[i + 2]);
    a_null = K_null.cwiseProduct(q_null - q) - D_null.cwiseProduct(qd);
    gamma_0 = B * a_null;
    return 1.0;
  }
  const double k_z = arg[i][0], k_att = arg[i + 1][0], k_d = arg[i + 2][0], z_off = arg[i + 3][0],
               phi_des = arg[i + 4][0];
  J6 J_L4, J_L5;
  J_L4.setZero(); J_L5.setZero();
  pinocchio::getFrameJacobian(c.arm, c.arm_data, c.L4, LWA, J_L4);
  pinocchio::getFrameJacobian(c.arm, c.arm_data, c.L5, LWA, J_L5);
  const auto &oL4 = c.arm_data.oMf[c.L4], &oL5 = c.arm_data.oMf[c.L5];
  double cos_L5;
  V3 Phi_L5 = zyx(oL5.rotation(), cos_L5);
  J6 J_im;
  J_im.topRows<3>() = J_L4.topRows<3>();
  J_im.bottomRows<3>() = Rates(Phi_L5, cos_L5, arg[c.i_pivot + 2][0]).Tinv() * J_L5.bottomRows<3>();
  V6 w = -k_d * (J_im * Map7(arg[1]));
  w[2] += k_z * (b_p_E[2] + z_off - oL4.translation()[2]);
  w[5] += k_att * wrap(phi_des - Phi_L5[2]);
  gamma_0 = J_im.transpose() * w;
  return cos_L5;
}

// Smallest pivot of the LDL^T of a 6x6 from its LLT (d_j = l_jj^2); -inf when not positive definite.
double llt_pivot_min(const Eigen::LLT<M6> &llt) {
  return llt.info() == Eigen::Success ? llt.matrixLLT().diagonal().cwiseAbs2().minCoeff() : -INFINITY;
}

// The law's damped factorization (docs/law.md "Damping"): unpivoted LDL^T, each pivot under bound raised
// to at least value (NaN: set to value) before its column is divided. Returns E = d_used - d_raw (L D L^T = M + diag(E))
// and the smallest raw pivot.
V6 raised_pivots(const M6 &M, double bound, double value, double &pivot_min) {
  double d[6], L[6][6];
  V6 E;
  pivot_min = INFINITY;
  for (int j = 0; j < 6; ++j) {
    double s = M(j, j);
    for (int k = 0; k < j; ++k) s -= L[j][k] * L[j][k] * d[k];
    pivot_min = s < pivot_min ? s : pivot_min;
    d[j] = s >= bound || s > value ? s : value;
    E[j] = d[j] - s;
    for (int i = j + 1; i < 6; ++i) {
      double t = M(i, j);
      for (int k = 0; k < j; ++k) t -= L[i][k] * L[j][k] * d[k];
      L[i][j] = t / d[j];
    }
  }
  return E;
}

// LLT of Lambda_S^-1, or of Lambda_S^-1 + E when a pivot is short; pivot_min as the law reports it.
void factor_lambda(const M6 &Lsi, double bound, double value, Eigen::LLT<M6> &llt, double &pivot_min) {
  llt.compute(Lsi);
  pivot_min = llt_pivot_min(llt);
  if (!(pivot_min >= bound)) llt.compute(Lsi + M6(raised_pivots(Lsi, bound, value, pivot_min).asDiagonal()));
}

void write(double *const *res, const V7 &tau, const V6 &x, const V6 &xd, const V6 &a, const V3 &ws_F,
           double pivot_min, double cos_theta, double cos_null) {
  Eigen::Map<V7>{res[0]} = tau;
  Eigen::Map<V6>{res[1]} = x;
  Eigen::Map<V6>{res[2]} = xd;
  Eigen::Map<V6>{res[3]} = a;
  Eigen::Map<V3>{res[4]} = ws_F;
  res[5][0] = pivot_min;
  res[6][0] = cos_theta;
  res[7][0] = cos_null;
}

// The operational state of E in ws from J_S (E and S on one body: v_E = v_S + w x r), the drift
// J_dot_A qd, and the outer loop's a_cmd (docs/law.md).
struct Op {
  V3 b_p_E, r, ws_F;
  V6 x, xd, Jdot_A_qd, a;
  M3 T;
  double cos_theta;
};

Op op_state(const Ctx &c, const double *const *arg, const J6 &J_S, const V6 &b_Jdot_qd_E) {
  const auto &d = c.arm_data;
  Op o;
  o.b_p_E = d.oMf[c.E].translation();
  o.r = o.b_p_E - d.oMf[c.S].translation();
  const V3 Phi = zyx(c.ws_R_b * d.oMf[c.E].rotation(), o.cos_theta);
  const Rates rt(Phi, o.cos_theta, arg[c.i_pivot + 2][0]);
  const M3 Ti = rt.Tinv();
  o.T = rt.T();
  const V6 b_V_S = J_S * Map7(arg[1]);
  const V3 ws_v_E = c.ws_R_b * (b_V_S.head<3>() + b_V_S.tail<3>().cross(o.r)), ws_w = c.ws_R_b * b_V_S.tail<3>();
  o.x << c.ws_R_b * (o.b_p_E - c.b_p_ws), Phi;
  const V3 Phi_dot = Ti * ws_w;
  o.xd << ws_v_E, Phi_dot;
  o.Jdot_A_qd << c.ws_R_b * b_Jdot_qd_E.head<3>(), Ti * (c.ws_R_b * b_Jdot_qd_E.tail<3>() - rt.Tdot(Phi_dot) * Phi_dot);
  o.ws_F = c.ws_R_b * Map6(arg[2]).head<3>();
  o.a = outer_loop(arg, o.x, o.xd, o.ws_F);
  return o;
}

// A^-1 u for J_A = A J_S: shift_E_to_S rot_ws^T blkdiag(I, T) u.
V6 A_inv_times(const Ctx &c, const Op &o, const V6 &u) {
  const V3 b_u_w = c.ws_R_b.transpose() * (o.T * u.tail<3>());
  V6 out;
  out << c.ws_R_b.transpose() * u.head<3>() + o.r.cross(b_u_w), b_u_w;
  return out;
}

// The frame Jacobian J_S and E's classical acceleration, after a forward pass with (q, qd, 0) on arm_data.
void sensor_kinematics(Ctx &c, J6 &J_S, V6 &b_Jdot_qd_E) {
  for (auto f : {c.S, c.E, c.L4, c.L5}) pinocchio::updateFramePlacement(c.arm, c.arm_data, f);
  J_S.setZero();
  pinocchio::getFrameJacobian(c.arm, c.arm_data, c.S, LWA, J_S);
  b_Jdot_qd_E = pinocchio::getFrameClassicalAcceleration(c.arm, c.arm_data, c.E, LWA).toVector();
}

}  // namespace

extern "C" {

// null_task: 0 elbow (L4, L5 = its frames), 1 posture (L4, L5 unused); n_null_inputs: how many inputs
// the task has (5 or 3), so pivot_bound is arg[13 + n_null_inputs].
void *pinb_create(const char *urdf, const char *arm_urdf, const char *S, const char *E, const char *L4, const char *L5,
                  const double *b_p_ws, const double *b_R_ws_rowmajor, int gravity_in_law, int null_task,
                  int n_null_inputs) {
  try {
    auto *c = new Ctx;
    pinocchio::urdf::buildModel(urdf, c->model);
    pinocchio::urdf::buildModel(arm_urdf, c->arm);
    for (auto *m : {&c->model, &c->arm})
      if (m->nv != NV || m->nq != NV) {
        std::fprintf(stderr, "pinb_create: %s has nv = %d, the baseline is built for %d\n",
                     m == &c->arm ? arm_urdf : urdf, m->nv, NV);
        delete c;
        return nullptr;
      }
    c->elbow = null_task == 0;
    c->i_null = 13;
    c->i_pivot = 13 + n_null_inputs;
    if ((c->elbow && n_null_inputs != 5) || (!c->elbow && n_null_inputs != 3)) {
      std::fprintf(stderr, "pinb_create: null task %d with %d inputs\n", null_task, n_null_inputs);
      delete c;
      return nullptr;
    }
    c->model_h = c->model;
    if (!gravity_in_law) c->model_h.gravity.setZero();
    c->arm_h = c->arm;
    c->arm_h.gravity.setZero();  // C qd of the arm; G (if in the law) is the whole robot's
    c->data = pinocchio::Data(c->model);
    c->arm_data = pinocchio::Data(c->arm);
    std::vector<const char *> names = {S, E};
    if (c->elbow) names.insert(names.end(), {L4, L5});
    std::vector<pinocchio::FrameIndex> ids;
    for (auto *name : names) {
      if (!c->arm.existFrame(name) || !c->model.existFrame(name) ||
          c->arm.getFrameId(name) != c->model.getFrameId(name)) {
        std::fprintf(stderr, "pinb_create: frame %s missing, or not the same in %s and %s\n", name, urdf, arm_urdf);
        delete c;
        return nullptr;
      }
      ids.push_back(c->arm.getFrameId(name));
    }
    c->S = ids[0];
    c->E = ids[1];
    c->L4 = c->elbow ? ids[2] : c->S;  // posture: S placeholders (updated, unused)
    c->L5 = c->elbow ? ids[3] : c->S;
    const auto &fS = c->arm.frames[c->S];
    c->contact.emplace_back(pinocchio::CONTACT_6D, c->arm, fS.parentJoint, fS.placement, pinocchio::LOCAL);
    c->contact_data.emplace_back(c->contact.back());
    c->delassus_data = pinocchio::Data(c->arm);
    c->b_p_ws = Map3(b_p_ws);
    c->ws_R_b = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b_R_ws_rowmajor).transpose();
    c->gravity_in_law = gravity_in_law != 0;
    return c;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "pinb_create: %s\n", e.what());
    return nullptr;
  }
}

int pinb_hic_best(void *ctx, const double *const *arg, double *const *res) {
  Ctx &c = *static_cast<Ctx *>(ctx);
  auto &m = c.arm;
  auto &d = c.arm_data;
  Map7 q(arg[0]), qd(arg[1]);
  Map6 w_S(arg[2]);
  const double pivot_bound = arg[c.i_pivot][0], mu_fallback = arg[c.i_pivot + 1][0];

  pinocchio::crba(m, d, q, pinocchio::Convention::WORLD);  // data.M (upper, arm) and data.J
  pinocchio::forwardKinematics(m, d, q, qd, c.zero);       // oMi, v, a (qdd = 0)
  V7 h = pinocchio::rnea(c.arm_h, d, q, qd, c.zero);       // C qd of the arm
  if (c.gravity_in_law) h += pinocchio::computeGeneralizedGravity(c.model, c.data, q);  // G: whole robot
  J6 J_S;
  V6 b_Jdot_qd_E;
  sensor_kinematics(c, J_S, b_Jdot_qd_E);
  const Op o = op_state(c, arg, J_S, b_Jdot_qd_E);
  const M7 B = d.M.selfadjointView<Eigen::Upper>();
  V7 gamma_0, a_null;
  const double cos_null = null_space(c, arg, B, o.b_p_E, gamma_0, a_null);

  // inner loop: one LLT of B, one of Lambda_S^-1 (a second one of Lambda_S^-1 + E when a pivot is short)
  const Eigen::LLT<M7> llt_B(B);
  const Eigen::Matrix<double, NV, 6> Binv_JT = llt_B.solve(J_S.transpose());
  const M6 Lsi = J_S * Binv_JT;
  Eigen::LLT<M6> llt_L;
  double pivot_min;
  factor_lambda(Lsi, pivot_bound, mu_fallback, llt_L, pivot_min);
  const V6 J_Binv_gamma_0 = c.elbow ? V6(Binv_JT.transpose() * gamma_0) : V6(J_S * a_null);
  const V6 wrench = llt_L.solve(A_inv_times(c, o, o.a - o.Jdot_A_qd) - J_Binv_gamma_0);
  const V7 tau = h + gamma_0 + J_S.transpose() * (w_S + wrench);
  write(res, tau, o.x, o.xd, o.a, o.ws_F, pivot_min, o.cos_theta, cos_null);
  return 0;
}

int pinb_hic_delassus(void *ctx, const double *const *arg, double *const *res) {
  Ctx &c = *static_cast<Ctx *>(ctx);
  auto &m = c.arm;
  auto &d = c.arm_data;
  Map7 q(arg[0]), qd(arg[1]);
  Map6 w_S(arg[2]);
  const double pivot_bound = arg[c.i_pivot][0], mu_fallback = arg[c.i_pivot + 1][0];

  pinocchio::forwardKinematics(m, d, q, qd, c.zero);       // oMi, v, a (qdd = 0)
  V7 h = pinocchio::rnea(c.arm_h, d, q, qd, c.zero);       // C qd of the arm
  if (c.gravity_in_law) h += pinocchio::computeGeneralizedGravity(c.model, c.data, q);  // G: whole robot
  pinocchio::computeJointJacobians(m, d, q);
  J6 J_S;
  V6 b_Jdot_qd_E;
  sensor_kinematics(c, J_S, b_Jdot_qd_E);
  const Op o = op_state(c, arg, J_S, b_Jdot_qd_E);
  V7 gamma_0, a_null;
  M7 B;  // posture: gamma_0 = B a_null by rnea(q, 0, a_null) without gravity (O(n)), no CRBA
  double cos_null = 1.0;
  if (c.elbow) {
    cos_null = null_space(c, arg, B, o.b_p_E, gamma_0, a_null);
  } else {
    Map7 q_null(arg[c.i_null]), K_null(arg[c.i_null + 1]), D_null(arg[c.i_null + 2]);
    a_null = K_null.cwiseProduct(q_null - q) - D_null.cwiseProduct(qd);
    gamma_0 = pinocchio::rnea(c.arm_h, c.delassus_data, q, c.zero, a_null);
  }

  // Lambda_S^-1 in S axes by the OSIM recursion, rotated to base axes; B^-1 gamma_0 by ABA (v = 0, no
  // gravity) for the elbow task (posture: B^-1 gamma_0 = a_null)
  M6 Lsi_S;
  pinocchio::computeDelassusMatrix(m, c.delassus_data, q, c.contact, c.contact_data, Lsi_S, 0.0);
  M6 rot = M6::Zero();
  rot.topLeftCorner<3, 3>() = rot.bottomRightCorner<3, 3>() = d.oMf[c.S].rotation();
  const M6 Lsi = rot * Lsi_S.selfadjointView<Eigen::Upper>() * rot.transpose();
  Eigen::LLT<M6> llt_L;
  double pivot_min;
  factor_lambda(Lsi, pivot_bound, mu_fallback, llt_L, pivot_min);
  const V7 Binv_gamma_0 = c.elbow ? V7(pinocchio::aba(c.arm_h, c.delassus_data, q, c.zero, gamma_0)) : a_null;
  const V6 wrench = llt_L.solve(A_inv_times(c, o, o.a - o.Jdot_A_qd) - J_S * Binv_gamma_0);
  const V7 tau = h + gamma_0 + J_S.transpose() * (w_S + wrench);
  write(res, tau, o.x, o.xd, o.a, o.ws_F, pivot_min, o.cos_theta, cos_null);
  return 0;
}

int pinb_hic_literal(void *ctx, const double *const *arg, double *const *res) {
  Ctx &c = *static_cast<Ctx *>(ctx);
  auto &m = c.arm;
  auto &d = c.arm_data;
  Map7 q(arg[0]), qd(arg[1]);
  Map6 w_S(arg[2]);
  const double pivot_bound = arg[c.i_pivot][0], mu_fallback = arg[c.i_pivot + 1][0], cos_min = arg[c.i_pivot + 2][0];

  pinocchio::computeMinverse(m, d, q);
  M7 Binv = d.Minv;
  Binv.triangularView<Eigen::StrictlyLower>() = Binv.transpose();
  V7 h = pinocchio::nonLinearEffects(m, d, q, qd) - pinocchio::computeGeneralizedGravity(m, d, q);  // C qd, arm
  if (c.gravity_in_law) h += pinocchio::computeGeneralizedGravity(c.model, c.data, q);  // G: whole robot
  pinocchio::computeJointJacobians(m, d, q);
  pinocchio::forwardKinematics(m, d, q, qd, c.zero);
  pinocchio::updateFramePlacements(m, d);
  J6 J_S, J_E;
  J_S.setZero(); J_E.setZero();
  pinocchio::getFrameJacobian(m, d, c.S, LWA, J_S);
  pinocchio::getFrameJacobian(m, d, c.E, LWA, J_E);
  const V6 b_Jdot_qd_E = pinocchio::getFrameClassicalAcceleration(m, d, c.E, LWA).toVector();

  const V3 b_p_E = d.oMf[c.E].translation(), r = b_p_E - d.oMf[c.S].translation();
  double cos_theta;
  const V3 Phi = zyx(c.ws_R_b * d.oMf[c.E].rotation(), cos_theta);
  const Rates rt(Phi, cos_theta, cos_min);
  const M3 Ti = rt.Tinv();
  M6 rot_ws = M6::Zero(), blk_Ti = M6::Identity(), shift = M6::Identity();
  rot_ws.topLeftCorner<3, 3>() = c.ws_R_b;
  rot_ws.bottomRightCorner<3, 3>() = c.ws_R_b;
  blk_Ti.bottomRightCorner<3, 3>() = Ti;
  shift.topRightCorner<3, 3>() = -skew(r);
  const J6 ws_J_E = rot_ws * J_E;
  const J6 J_A = blk_Ti * ws_J_E;
  V6 x;
  x << c.ws_R_b * (b_p_E - c.b_p_ws), Phi;
  const V6 xd = J_A * qd;
  M6 blk_TiTdTi = M6::Zero();
  blk_TiTdTi.bottomRightCorner<3, 3>() = -Ti * rt.Tdot(xd.tail<3>()) * Ti;
  const V6 Jdot_A_qd = blk_TiTdTi * (ws_J_E * qd) + blk_Ti * rot_ws * b_Jdot_qd_E;
  const V3 ws_F = c.ws_R_b * w_S.head<3>();
  const V6 a = outer_loop(arg, x, xd, ws_F);
  V7 gamma_0, a_null;
  M7 B = M7::Zero();  // posture: gamma_0 = B a_null with B by crba (the reference's formula)
  if (!c.elbow) B = pinocchio::crba(m, d, q).selfadjointView<Eigen::Upper>();
  const double cos_null = null_space(c, arg, B, b_p_E, gamma_0, a_null);

  // the damping's diagonal E and pivot_min from the raised LDL^T of the exact Lambda_S^-1 (docs/law.md)
  const M6 Lsi_exact = J_S * Binv * J_S.transpose();
  double pivot_min;
  const V6 E = raised_pivots(Lsi_exact, pivot_bound, mu_fallback, pivot_min);
  const M6 A = blk_Ti * rot_ws * shift;
  const M6 Lambda_S = (Lsi_exact + M6(E.asDiagonal())).inverse();
  const M6 Lambda_A = (J_A * Binv * J_S.transpose() + A * E.asDiagonal()).inverse();
  const Eigen::Matrix<double, NV, 6> Jbar_S = Binv * J_S.transpose() * Lambda_S;
  const M7 N = M7::Identity() - J_S.transpose() * Jbar_S.transpose();
  const V7 tau = h + J_S.transpose() * (Lambda_A * a - Lambda_A * Jdot_A_qd + w_S) + N * gamma_0;
  write(res, tau, x, xd, a, ws_F, pivot_min, cos_theta, cos_null);
  return 0;
}

// approach_tau inputs: q, qd, q_d, qd_d, qdd_d, K_p, K_d -> tau
static V7 p2p_acceleration(const double *const *arg) {
  Map7 q(arg[0]), qd(arg[1]), q_d(arg[2]), qd_d(arg[3]), qdd_d(arg[4]), K_p(arg[5]), K_d(arg[6]);
  return qdd_d + K_d.cwiseProduct(qd_d - qd) + K_p.cwiseProduct(q_d - q);
}

int pinb_approach_rnea(void *ctx, const double *const *arg, double *const *res) {
  Ctx &c = *static_cast<Ctx *>(ctx);
  Eigen::Map<V7>{res[0]} = pinocchio::rnea(c.model_h, c.data, Map7(arg[0]), Map7(arg[1]), p2p_acceleration(arg));
  return 0;
}

int pinb_approach_crba(void *ctx, const double *const *arg, double *const *res) {
  Ctx &c = *static_cast<Ctx *>(ctx);
  Map7 q(arg[0]), qd(arg[1]);
  pinocchio::crba(c.model, c.data, q, pinocchio::Convention::WORLD);
  const V7 h = pinocchio::rnea(c.model_h, c.data, q, qd, c.zero);
  const M7 B = c.data.M.selfadjointView<Eigen::Upper>();
  Eigen::Map<V7>{res[0]} = h + B * p2p_acceleration(arg);
  return 0;
}

}  // extern "C"
