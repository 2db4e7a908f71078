// hicgen_fri_system.hpp -- the generated controller inside a hardware interface, in the shape of a
// ros2_control SystemInterface (on_configure / on_activate / on_deactivate / read / write) driving a
// KUKA FRI-style torque loop: read the state, step the controller, write the command, every cycle.
//
// Why the controller sits in the hardware interface and not in a ros2_control controller: its safety
// reactions (HOLD, RETRACT, BRAKE from the last valid state) must act in the same cycle as the sample
// that triggers them, even when the upstream controllers or the middleware stall. Upstream code only
// sets references (set_hic_reference; an approach phase adds lwr4plus_approach_start; in ROS: command
// interfaces such as "hic/x_des/0") and reads the state and the diagnostics (state interfaces).
//
// Mapping onto ROS 2 (not compiled here): derive from hardware_interface::SystemInterface, take the
// params file from the <ros2_control> <param name="params_file">, return
// hardware_interface::CallbackReturn / return_type, export q, tau and the diagnostics as state
// interfaces and the references as command interfaces, run read() and write() from the controller
// manager's real-time loop (1 kHz = params dt).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "lwr4plus.h"
#include "stub_fri.hpp"

namespace hicgen_example {

enum class CallbackReturn { SUCCESS, FAILURE, ERROR };  // rclcpp_lifecycle's LifecycleNodeInterface
enum class return_type { OK, ERROR };                   // hardware_interface::return_type

class HicgenFriSystem {
 public:
  explicit HicgenFriSystem(StubFri& robot) : robot_(robot) {}

  // Lifecycle. on_configure: parameters from the file (defaults = the robot config's), checked;
  // on_activate: init with the torque the robot is commanded now (bumpless) and hold the joints where
  // they are; on_deactivate: stop commanding, the robot holds itself.
  CallbackReturn on_configure(const std::string& params_file);
  CallbackReturn on_activate();
  CallbackReturn on_deactivate();

  // The real-time cycle: read the state packet; step the controller and send the torque. write returns
  // ERROR when the controller cannot command safely any more (no valid params, or braked to rest after a
  // fault): the controller manager then deactivates the interface.
  return_type read();
  return_type write();

  // References (from upstream, between cycles).
  void set_hic_reference(const lwr4plus_hic_ref& ref);                  // hybrid force/position control
  bool hold_pose_reference(lwr4plus_hic_ref* ref) const;                // HIC reference: hold E where it is

  const lwr4plus_diagnostics& diagnostics() const { return diag_; }
  const std::string& error() const { return error_; }
  long faults_reported() const { return faults_reported_; }
  double last_step_us() const { return step_us_; }

 private:
  void report(std::uint32_t status);

  StubFri& robot_;
  lwr4plus_controller ctrl_{};
  lwr4plus_params params_{};
  lwr4plus_hic_ref ref_{};
  lwr4plus_diagnostics diag_{};
  FriState state_{};
  bool configured_ = false, active_ = false, hic_ = false;
  std::uint32_t warned_ = 0, latched_seen_ = 0;
  long faults_reported_ = 0;
  double step_us_ = 0.0;
  std::string error_;
};

}  // namespace hicgen_example
