/* plant.c -- the MuJoCo twin (see plant.h); names as in hicgen/scene.py. */
#include "plant.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int find(const mjModel *m, int type, const char *name, char *err, int err_size) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) snprintf(err, (size_t)err_size, "scene: no %s named \"%s\" (a hicgen scene.xml has it)",
                       type == mjOBJ_GEOM ? "geom" : type == mjOBJ_BODY ? "body" : type == mjOBJ_SITE ? "site"
                       : type == mjOBJ_SENSOR ? "sensor" : "numeric", name);
  return id;
}

/* v_ws = b_R_ws^T (v_b - b_p_ws) (point) */
static void to_ws(const plant_t *p, const double *v_b, double *v_ws) {
  double d[3];
  int i;
  for (i = 0; i < 3; ++i) d[i] = v_b[i] - p->b_p_ws[i];
  for (i = 0; i < 3; ++i) v_ws[i] = p->b_R_ws[i] * d[0] + p->b_R_ws[3 + i] * d[1] + p->b_R_ws[6 + i] * d[2];
}

int plant_load(plant_t *p, const char *scene_xml, int nj, char *err, int err_size) {
  static const char *pads[4] = {"hand_pad_0", "hand_pad_1", "hand_pad_2", "hand_pad_3"};
  char load_err[1000] = "";
  double R[9], c[3];
  int i, j, ws_site, n = 0;
  memset(p, 0, sizeof *p);
  p->m = mj_loadXML(scene_xml, 0, load_err, (int)sizeof load_err);
  if (!p->m) {
    snprintf(err, (size_t)err_size, "%s: %s", scene_xml, load_err);
    return -1;
  }
  p->d = mj_makeData(p->m);
  if ((p->obj_body = find(p->m, mjOBJ_BODY, "object", err, err_size)) < 0 ||
      (p->obj_geom = find(p->m, mjOBJ_GEOM, "object", err, err_size)) < 0 ||
      (p->table_geom = find(p->m, mjOBJ_GEOM, "table", err, err_size)) < 0 ||
      (p->ft_site = find(p->m, mjOBJ_SITE, "ft_site", err, err_size)) < 0 ||
      (ws_site = find(p->m, mjOBJ_SITE, "ws", err, err_size)) < 0 ||
      (i = find(p->m, mjOBJ_SENSOR, "ft_force", err, err_size)) < 0)
    return -1;
  p->force_adr = p->m->sensor_adr[i];
  if ((i = find(p->m, mjOBJ_SENSOR, "ft_torque", err, err_size)) < 0) return -1;
  p->torque_adr = p->m->sensor_adr[i];
  for (i = 0; i < 4; ++i)
    if ((p->pad[i] = find(p->m, mjOBJ_GEOM, pads[i], err, err_size)) < 0) return -1;
  if ((i = find(p->m, mjOBJ_NUMERIC, "object_table_friction", err, err_size)) < 0) return -1;
  p->mu = p->m->numeric_data[p->m->numeric_adr[i]];
  p->r_yaw = p->m->numeric_data[p->m->numeric_adr[i] + 1];
  p->ft_body = p->m->site_bodyid[p->ft_site];
  if (p->m->body_dofnum[p->obj_body] != 3) {
    snprintf(err, (size_t)err_size, "%s: body \"object\" has %d dofs, expected 3 (x, y, yaw on the table)", scene_xml,
             p->m->body_dofnum[p->obj_body]);
    return -1;
  }
  p->obj_dof = p->m->body_dofadr[p->obj_body];
  for (j = 0; j < p->m->njnt; ++j) { /* the robot: every joint not on the object, in order */
    if (p->m->jnt_bodyid[j] == p->obj_body) continue;
    if (n < PLANT_MAX_JOINTS) {
      p->qadr[n] = p->m->jnt_qposadr[j];
      p->dofadr[n] = p->m->jnt_dofadr[j];
    }
    ++n;
  }
  if (n != nj || p->m->nu != nj) {
    snprintf(err, (size_t)err_size, "%s: %d robot joints and %d motors, the controller has %d joints", scene_xml, n,
             (int)p->m->nu, nj);
    return -1;
  }
  p->nj = nj;
  mj_forward(p->m, p->d);
  memcpy(p->b_p_ws, p->d->site_xpos + 3 * ws_site, sizeof p->b_p_ws);
  memcpy(p->b_R_ws, p->d->site_xmat + 9 * ws_site, sizeof p->b_R_ws);
  mju_quat2Mat(R, p->m->geom_quat + 4 * p->table_geom); /* table axes in world: gravity along -z_table */
  p->g_n = -(p->m->opt.gravity[0] * R[2] + p->m->opt.gravity[1] * R[5] + p->m->opt.gravity[2] * R[8]);
  to_ws(p, p->d->geom_xpos + 3 * p->table_geom, c); /* table top spans x_ws <= its centre + half length */
  p->table_edge_x_ws = c[0] + p->m->geom_size[3 * p->table_geom];
  to_ws(p, p->d->geom_xpos + 3 * p->obj_geom, c);
  p->object_top_z_ws = c[2] + p->m->geom_size[3 * p->obj_geom + 2];
  p->object_half[0] = p->m->geom_size[3 * p->obj_geom];
  p->object_half[1] = p->m->geom_size[3 * p->obj_geom + 1];
  p->object_xy_ws[0] = c[0];
  p->object_xy_ws[1] = c[1];
  return 0;
}

void plant_free(plant_t *p) {
  if (p->d) mj_deleteData(p->d);
  if (p->m) mj_deleteModel(p->m);
  p->m = 0;
  p->d = 0;
}

int plant_reset_home(plant_t *p) {
  const int key = mj_name2id(p->m, mjOBJ_KEY, "home");
  if (key < 0) return -1;
  mj_resetDataKeyframe(p->m, p->d, key);
  mj_forward(p->m, p->d);
  return 0;
}

/* splitmix64 and Box-Muller: the sensor noise, reproducible from the seed. */
static double uniform01(uint64_t *s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return ((double)(z >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(uint64_t *s) {
  const double u = uniform01(s), v = uniform01(s);
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

void plant_set_sensor(plant_t *p, const double bias[6], double force_std, double torque_std, uint64_t seed) {
  memcpy(p->bias, bias, sizeof p->bias);
  p->noise_std[0] = force_std;
  p->noise_std[1] = torque_std;
  p->rng = seed;
}

void plant_q(const plant_t *p, double *q) {
  int i;
  for (i = 0; i < p->nj; ++i) q[i] = p->d->qpos[p->qadr[i]];
}

void plant_ft_reading(plant_t *p, double w[6]) {
  int i;
  for (i = 0; i < 3; ++i) {
    w[i] = -p->d->sensordata[p->force_adr + i] + p->bias[i] + p->noise_std[0] * gauss(&p->rng);
    w[3 + i] = -p->d->sensordata[p->torque_adr + i] + p->bias[3 + i] + p->noise_std[1] * gauss(&p->rng);
  }
}

void plant_apply(plant_t *p, const double *tau) {
  int i;
  for (i = 0; i < p->nj; ++i) p->d->ctrl[i] = tau[i];
}

static int is_pad(const plant_t *p, int g) { return g == p->pad[0] || g == p->pad[1] || g == p->pad[2] || g == p->pad[3]; }

double plant_contact_force(const plant_t *p) {
  double f[6], total = 0.0;
  int i;
  for (i = 0; i < p->d->ncon; ++i) {
    const int g0 = p->d->contact[i].geom[0], g1 = p->d->contact[i].geom[1];
    if ((is_pad(p, g0) && g1 == p->obj_geom) || (is_pad(p, g1) && g0 == p->obj_geom)) {
      mj_contactForce(p->m, p->d, i, f);
      total += f[0];
    }
  }
  return total > 0.0 ? total : 0.0;
}

void plant_step(plant_t *p) {
  /* N on the table under the object = m g + the pad's normal force on it (contacts of the last step) */
  double N = p->m->body_mass[p->obj_body] * p->g_n + plant_contact_force(p), f;
  f = p->mu * (N > 0.0 ? N : 0.0);
  p->m->dof_frictionloss[p->obj_dof] = p->m->dof_frictionloss[p->obj_dof + 1] = f;
  p->m->dof_frictionloss[p->obj_dof + 2] = f * p->r_yaw;
  mj_step(p->m, p->d);
}

double plant_time(const plant_t *p) { return p->d->time; }
double plant_timestep(const plant_t *p) { return p->m->opt.timestep; }

void plant_object_ws(const plant_t *p, double pose[4]) {
  const double *R = p->d->xmat + 9 * p->obj_body, *W = p->b_R_ws;
  /* yaw of ws_R_obj = b_R_ws^T R: atan2(row 1 . col 0, row 0 . col 0) */
  const double r00 = W[0] * R[0] + W[3] * R[3] + W[6] * R[6], r10 = W[1] * R[0] + W[4] * R[3] + W[7] * R[6];
  to_ws(p, p->d->xpos + 3 * p->obj_body, pose);
  pose[3] = atan2(r10, r00);
}

double plant_overhang(const plant_t *p) {
  double o[4];
  plant_object_ws(p, o);
  return o[0] + fabs(cos(o[3])) * p->object_half[0] + fabs(sin(o[3])) * p->object_half[1] - p->table_edge_x_ws;
}

void plant_payload_truth(plant_t *p, double *mass, double com_S[3]) {
  const double *R, *s;
  double d[3];
  int i;
  mj_kinematics(p->m, p->d);
  mj_comPos(p->m, p->d);
  R = p->d->site_xmat + 9 * p->ft_site;
  s = p->d->site_xpos + 3 * p->ft_site;
  *mass = p->m->body_subtreemass[p->ft_body];
  for (i = 0; i < 3; ++i) d[i] = p->d->subtree_com[3 * p->ft_body + i] - s[i];
  for (i = 0; i < 3; ++i) com_S[i] = R[i] * d[0] + R[3 + i] * d[1] + R[6 + i] * d[2];
}
