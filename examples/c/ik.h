/* ik.h -- inverse kinematics of E on the controller's own model (the generated forward_kinematics):
 * the seed's approach target q_f = IK(x_des), as hicgen/sim/ik.py (damped least squares, a pull
 * towards q_near in the null space, joint limits). */
#ifndef IK_H
#define IK_H

#include "hic.h"

/* x = [ws_p_E (m); psi, theta, phi (rad)] of E in ws at q (the law's forward_kinematics). Returns 0 or -1. */
int fk_x(const double q[NJ], double x[6]);
/* q_out with fk_x(q_out) = x_target (residual under 1e-10), within [q_min + margin, q_max - margin],
 * from q_near and pulled towards it. Returns 0, or -1 when it does not converge inside the limits. */
int ik_solve(const double x_target[6], const double q_near[NJ], const double q_min[NJ], const double q_max[NJ],
             double margin, double q_out[NJ]);

#endif
