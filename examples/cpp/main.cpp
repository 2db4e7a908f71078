// main.cpp -- a controller manager in miniature for HicgenFriSystem on the stub robot: the lifecycle
// and the read -> write cycle a ros2_control controller manager or an FRI callback would run.
//
//   configure (params file) -> activate (bumpless, joints held) -> HIC: hold the pose
//   -> a corrupted joint sample: Q_INVALID -> BRAKE -> write() = ERROR -> deactivate
//   -> activate again (bumpless from the braking torque) -> HIC hold -> deactivate
//
//   usage: fri_example [params.txt]      exit 0 when the sequence ran as described
#include <algorithm>
#include <cstdio>
#include <vector>

#include "hicgen_fri_system.hpp"

using namespace hicgen_example;

namespace {
const char* str(CallbackReturn r) {
  return r == CallbackReturn::SUCCESS ? "SUCCESS" : r == CallbackReturn::FAILURE ? "FAILURE" : "ERROR";
}

// n cycles of read -> write; returns the cycle at which write() said ERROR, or -1.
int run(HicgenFriSystem& sys, StubFri& robot, int n, int corrupt_at, std::vector<double>& step_us) {
  for (int k = 0; k < n; ++k) {
    if (k == corrupt_at) robot.corrupt_next_sample();
    sys.read();
    const return_type r = sys.write();
    step_us.push_back(sys.last_step_us());
    if (r == return_type::ERROR) return k;
  }
  return -1;
}
}  // namespace

int main(int argc, char** argv) {
  const std::string params_file = argc > 1 ? argv[1] : "params.txt";
  const std::array<double, NJ> q0 = {0.0, -0.8, 0.0, 1.6, 0.0, -0.74, 0.0};  // the robot's q_home
  StubFri robot(q0);
  HicgenFriSystem sys(robot);
  std::vector<double> step_us;

  CallbackReturn r = sys.on_configure(params_file);
  std::printf("on_configure(%s): %s%s%s\n", params_file.c_str(), str(r), sys.error().empty() ? "" : ": ",
              sys.error().c_str());
  if (r != CallbackReturn::SUCCESS) return 1;
  r = sys.on_activate();
  std::printf("on_activate: %s (bumpless from the commanded torque)\n", str(r));
  if (r != CallbackReturn::SUCCESS) return 1;

  if (run(sys, robot, 300, -1, step_us) >= 0) return 1;  // joints held where they were
  lwr4plus_hic_ref hold{};
  if (!sys.hold_pose_reference(&hold)) return 1;
  sys.set_hic_reference(hold);
  const int failed_at = run(sys, robot, 1000, 500, step_us);  // the 500th HIC sample is corrupted
  std::printf("write: %s at HIC cycle %d: %s\n", failed_at >= 0 ? "ERROR" : "OK", failed_at, sys.error().c_str());
  if (failed_at < 0) return 1;
  r = sys.on_deactivate();
  std::printf("on_deactivate: %s (the robot holds itself: %s)\n", str(r), robot.holding() ? "yes" : "no");

  r = sys.on_activate();  // after the cause is gone: a fresh init, bumpless from the braking torque
  std::printf("on_activate: %s (bumpless from the commanded torque)\n", str(r));
  if (r != CallbackReturn::SUCCESS || !sys.hold_pose_reference(&hold)) return 1;
  sys.set_hic_reference(hold);
  if (run(sys, robot, 500, -1, step_us) >= 0) return 1;
  std::printf("on_deactivate: %s\n", str(sys.on_deactivate()));

  std::sort(step_us.begin(), step_us.end());
  std::printf("%ld commands sent, %ld fault(s) reported; step time p50 %.2f us, max %.2f us\n", robot.commands(),
              sys.faults_reported(), step_us[step_us.size() / 2], step_us.back());
  return sys.faults_reported() == 1 ? 0 : 1;
}
