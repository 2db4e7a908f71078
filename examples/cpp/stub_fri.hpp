// stub_fri.hpp -- a stand-in for the robot connection (KUKA FRI, libfranka, a ros2_control hardware
// bus): one state packet in, one torque command out, per cycle. Here the arm stands still at q0 (as a
// robot in monitor mode, the commands are only counted); the F/T sensor reads the weight of the
// payload of params.txt at q_home plus its bias (H(s_g(q_home)) theta_ft, docs/law.md) with a little
// noise; one packet on request carries a non-finite joint angle (a corrupted sample), so that the fault
// path runs. No ROS, no robot.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "lwr4plus.h"

namespace hicgen_example {

constexpr int NJ = LWR4PLUS_NJ;

struct FriState {                 // what FRI's monitor/command packets give each cycle
  std::array<double, NJ> q{};     // measured joint positions (rad)
  std::array<double, NJ> tau_cmd{};  // torque commanded to the robot now (Nm): the bumpless start
  std::array<double, 6> w_meas{};    // raw F/T reading: hand on sensor, S axes, with bias (N, Nm)
};

class StubFri {
 public:
  explicit StubFri(const std::array<double, NJ>& q0) : q0_(q0) {}
  void corrupt_next_sample() { corrupt_ = true; }
  FriState receive() {
    FriState s;
    s.q = q0_;
    if (corrupt_) s.q[3] = std::numeric_limits<double>::quiet_NaN();
    corrupt_ = false;
    s.tau_cmd = tau_;
    static const double w0[6] = {-0.38722, 7.88, 7.00457, -0.769061, -0.0969142, 0.013032};
    for (int i = 0; i < 6; ++i) s.w_meas[i] = w0[i] + 0.01 * noise();
    return s;
  }
  void send(const std::array<double, NJ>& tau) { tau_ = tau; holding_ = false; ++commands_; }
  void hold() { holding_ = true; }  // hand the arm back to the robot's own position hold
  bool holding() const { return holding_; }
  long commands() const { return commands_; }

 private:
  double noise() {  // xorshift64 in [-1, 1): readings never repeat bit for bit (a frozen sensor does)
    rng_ ^= rng_ << 13; rng_ ^= rng_ >> 7; rng_ ^= rng_ << 17;
    return static_cast<double>(rng_ >> 11) / 4503599627370496.0 - 1.0;
  }
  std::array<double, NJ> q0_, tau_{};
  std::uint64_t rng_ = 88172645463325252ull;
  bool corrupt_ = false, holding_ = true;
  long commands_ = 0;
};

}  // namespace hicgen_example
