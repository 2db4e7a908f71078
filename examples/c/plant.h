/* plant.h -- the MuJoCo twin as the robot the controller drives (MuJoCo's C API, generated/<robot>/scene.xml).
 *
 * The same plant as hicgen/sim (twin.py, loop.py, sensor.py): the scene's robot bodies carry gravcomp
 * (the robot compensates its own gravity, FRI joint-impedance mode with K_j = 0) when the config says
 * so; the controller's torque goes to the joint motors; the F/T reading is the wrench the hand applies
 * to the sensor, w_meas = -(force, torque) of the ft_site's sensors (parent on hand, S axes), plus a
 * constant bias and Gaussian noise; the thin object slides on the table through planar joints whose
 * Coulomb friction mu N follows the actual normal force of the last physics step (twin.physics_step).
 */
#ifndef PLANT_H
#define PLANT_H

#include <stdint.h>

#include <mujoco/mujoco.h>

#define PLANT_MAX_JOINTS 16

typedef struct {
  mjModel *m;
  mjData *d;
  int nj, qadr[PLANT_MAX_JOINTS], dofadr[PLANT_MAX_JOINTS]; /* robot joints, in URDF order */
  int force_adr, torque_adr;                               /* sensordata of ft_force, ft_torque */
  int ft_site, ft_body;                                    /* S and the payload's root body */
  int obj_body, obj_geom, obj_dof, table_geom, pad[4];
  double mu, r_yaw, g_n;                                   /* table friction: mu N, mu N r; gravity along -z_table */
  double b_p_ws[3], b_R_ws[9];                             /* ws (the table frame) in the base = world */
  double table_edge_x_ws, object_top_z_ws, object_half[2]; /* task geometry from the scene */
  double object_xy_ws[2];                                  /* the object's initial centre */
  /* sensor model */
  double bias[6], noise_std[2];
  uint64_t rng;
} plant_t;

/* Load the scene; nj = the controller's joint count. Returns 0, or -1 with a message in err. */
int plant_load(plant_t *p, const char *scene_xml, int nj, char *err, int err_size);
void plant_free(plant_t *p);
/* Reset to the scene's keyframe "home" (q_home), at rest. Returns -1 without such a keyframe. */
int plant_reset_home(plant_t *p);
/* Sensor noise (std of force N, torque Nm) and its seed; bias (6, S axes). */
void plant_set_sensor(plant_t *p, const double bias[6], double force_std, double torque_std, uint64_t seed);

void plant_q(const plant_t *p, double *q);
void plant_ft_reading(plant_t *p, double w_meas[6]);
void plant_apply(plant_t *p, const double *tau);
/* One physics step (table friction from the last step's normal force). */
void plant_step(plant_t *p);
double plant_time(const plant_t *p);
double plant_timestep(const plant_t *p);

/* Ground truth for the report: pad-object normal force (N, >= 0), object pose in ws (x, y, z, yaw),
 * how far the object sticks out past the table edge (m), and the payload past the sensor (kg, CoM in S). */
double plant_contact_force(const plant_t *p);
void plant_object_ws(const plant_t *p, double pose[4]);
double plant_overhang(const plant_t *p);
void plant_payload_truth(plant_t *p, double *mass, double com_S[3]);

#endif
