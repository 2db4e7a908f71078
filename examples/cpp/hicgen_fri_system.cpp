// hicgen_fri_system.cpp -- see hicgen_fri_system.hpp.
#include "hicgen_fri_system.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "lwr4plus_law.h"  // the pure law (casadi calling convention): forward_kinematics for the hold pose
#include "params_file.hpp"

namespace hicgen_example {

namespace {
std::string status_names(std::uint32_t bits) {
  std::string out;
  for (int b = 0; b < 32; ++b)
    if ((bits >> b) & 1u)
      if (const char* name = lwr4plus_status_name(b)) out += (out.empty() ? "" : " ") + std::string(name);
  return out;
}

const char* reaction_name(std::uint32_t r) {
  static const char* names[] = {"NONE", "HOLD", "RETRACT", "BRAKE", "ZERO"};
  return r < 5 ? names[r] : "?";
}
}  // namespace

CallbackReturn HicgenFriSystem::on_configure(const std::string& params_file) {
  // the library must be the one this code was compiled against (header = library)
  if (lwr4plus_abi_version() != LWR4PLUS_ABI_VERSION || std::strcmp(lwr4plus_build_id(), LWR4PLUS_BUILD_ID) != 0 ||
      lwr4plus_sizeof_controller() != sizeof(lwr4plus_controller) || lwr4plus_sizeof_params() != sizeof(lwr4plus_params)) {
    error_ = "libhicgen_lwr4plus does not match lwr4plus.h (ABI, build id or struct sizes)";
    return CallbackReturn::ERROR;
  }
  error_ = load_params(params_file, &params_);
  configured_ = error_.empty();
  return configured_ ? CallbackReturn::SUCCESS : CallbackReturn::FAILURE;
}

CallbackReturn HicgenFriSystem::on_activate() {
  if (!configured_) {
    error_ = "on_activate before a successful on_configure";
    return CallbackReturn::ERROR;
  }
  // Bumpless: the rate limit starts from the torque the robot is commanded now, and the first command
  // holds the joints where they are (a joint trajectory of zero length through step_approach).
  state_ = robot_.receive();
  std::uint32_t st = lwr4plus_init(&ctrl_, &params_, state_.tau_cmd.data());
  if (st != 0) {
    int index = 0;
    const char* bad = lwr4plus_bad_param(&params_, &index);
    error_ = "init refused: " + status_names(st) + (bad ? " (parameter " + std::string(bad) + ")" : "");
    return CallbackReturn::ERROR;
  }
  if ((st = lwr4plus_approach_start(&ctrl_, state_.q.data(), state_.q.data(), 1.0)) != 0) {
    error_ = "cannot hold the current joint positions: " + status_names(st);
    return CallbackReturn::ERROR;
  }
  hic_ = false;
  active_ = true;
  latched_seen_ = warned_ = 0;
  return CallbackReturn::SUCCESS;
}

CallbackReturn HicgenFriSystem::on_deactivate() {
  active_ = false;
  robot_.hold();  // FRI: back to the robot's own position controller / monitor mode
  return CallbackReturn::SUCCESS;
}

return_type HicgenFriSystem::read() {
  state_ = robot_.receive();
  return return_type::OK;
}

void HicgenFriSystem::set_hic_reference(const lwr4plus_hic_ref& ref) {
  ref_ = ref;
  hic_ = true;
}

bool HicgenFriSystem::hold_pose_reference(lwr4plus_hic_ref* ref) const {
  const casadi_real* arg[lwr4plus_forward_kinematics_SZ_ARG + 1] = {state_.q.data()};
  double x[6], b_p_E[3];
  casadi_real* res[lwr4plus_forward_kinematics_SZ_RES + 1] = {x, b_p_E};
  casadi_int iw[lwr4plus_forward_kinematics_SZ_IW + 1];
  casadi_real w[lwr4plus_forward_kinematics_SZ_W + 1];
  if (lwr4plus_forward_kinematics(arg, res, iw, w, 0) != 0) return false;
  *ref = lwr4plus_hic_ref{};
  std::memcpy(ref->x_des, x, sizeof x);  // position control on every axis (s = 0) at the pose now
  return true;
}

return_type HicgenFriSystem::write() {
  if (!active_) return return_type::OK;
  std::array<double, NJ> tau{};
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint32_t st = hic_ ? lwr4plus_step_hic(&ctrl_, state_.q.data(), state_.w_meas.data(), &ref_, tau.data())
                                : lwr4plus_step_approach(&ctrl_, state_.q.data(), state_.w_meas.data(), tau.data());
  step_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  robot_.send(tau);  // always: the torque is finite and limited, also while a reaction runs
  lwr4plus_get_diagnostics(&ctrl_, &diag_);
  report(st);
  if (diag_.reaction == HICGEN_REACTION_ZERO) {  // no valid parameters: nothing safe to command
    error_ = "controller not initialised: " + status_names(st);
    return return_type::ERROR;
  }
  if (diag_.reaction == HICGEN_REACTION_BRAKE) {  // braking from the last valid state; once at rest, hand over
    double qd_max = 0.0;
    for (double v : diag_.qd) qd_max = std::fmax(qd_max, std::fabs(v));
    if (qd_max < 1e-3) {
      error_ = "braked to rest after " + status_names(diag_.latched);
      return return_type::ERROR;
    }
  }
  // HOLD and RETRACT run inside the controller (position control, moving away): keep cycling, upstream
  // sees diagnostics().latched and decides (e.g. clear after the cause is gone: deactivate + activate).
  return return_type::OK;
}

// Status bits -> logs. Faults once per latch with the reaction; warnings once per activation (a real
// system would count them and publish the diagnostics, never print in the real-time thread).
void HicgenFriSystem::report(std::uint32_t st) {
  const std::uint32_t fresh = diag_.latched & ~latched_seen_;
  if (fresh) {
    std::printf("fault: %s -> reaction %s\n", status_names(fresh).c_str(), reaction_name(diag_.reaction));
    latched_seen_ |= fresh;
    ++faults_reported_;
  }
  const std::uint32_t warnings = st & ~HICGEN_FAULT_MASK & ~HICGEN_FAULT_LATCHED & ~warned_;
  if (warnings) {
    std::printf("warning: %s\n", status_names(warnings).c_str());
    warned_ |= warnings;
  }
}

}  // namespace hicgen_example
