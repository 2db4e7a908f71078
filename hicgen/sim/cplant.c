/* cplant.c -- the twin's per-tick plumbing in C: the physics steps with the object-table friction, and the
   truth's computed head (the contact sums and the object's ws pose). Built by hicgen/sim/cplant.py against
   the MuJoCo of the `mujoco` wheel (its headers, its libmujoco), called by hicgen.sim.plant.TwinPlant.

   Each function is the Python of hicgen/sim/twin.py (physics_steps, table_normal_force, contact_sums) and
   TwinPlant._object_ws_tuple, operation for operation and in the same order, so both give the same bits:
   tests/test_cplant.py runs both on the same states. What it is for: the demo loop spends more time
   in those few lines of Python (a loop over the contacts, tuples of floats) than in mj_step.

   Python's max(0.0, x) is x > 0.0 ? x : 0.0 (NaN and -0.0 give 0.0), and max over the per-link sums keeps
   the first of equal values: both are written that way here. Models where the Python path differs or fails
   (flex contacts, geom gaps: contacts outside the constraint set) are refused by cplant.py.

   A MuJoCo error inside these functions (mju_error: an arena overflow, a bad id) does not end the process,
   as MuJoCo's default handler would: each entry point installs a handler that jumps back to it, and returns
   1 with the message in hicgen_cplant_error() (cplant.py raises it as mujoco.FatalError, as the bindings
   do). The handler is MuJoCo's process-wide mju_user_error, set for the call and restored after it: one
   thread at a time per process steps a C plant. */
#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <mujoco/mujoco.h>

static __thread jmp_buf* guard_jump;
static __thread char guard_message[512];

static void guard_on_error(const char* msg) {
  strncpy(guard_message, msg ? msg : "", sizeof guard_message - 1);
  guard_message[sizeof guard_message - 1] = 0;
  longjmp(*guard_jump, 1);
}

const char* hicgen_cplant_error(void) { return guard_message; }

/* the body of an entry point under the error handler: 0, or 1 after a MuJoCo error; the handler and the jump
   target of an enclosing call (a MuJoCo callback calling back in) are restored on both paths */
#define GUARDED(body)                                        \
  do {                                                       \
    jmp_buf jump;                                            \
    void (*previous)(const char*) = mju_user_error;          \
    jmp_buf* outer = guard_jump;                             \
    if (setjmp(jump)) {                                      \
      mju_user_error = previous;                             \
      guard_jump = outer;                                    \
      return 1;                                              \
    }                                                        \
    guard_jump = &jump;                                      \
    mju_user_error = guard_on_error;                         \
    body;                                                    \
    mju_user_error = previous;                               \
    guard_jump = outer;                                      \
    return 0;                                                \
  } while (0)

/* what the functions read besides the model and the data: hicgen/sim/cplant.py fills it from twin._Ids */
typedef struct {
  int ngeom;
  int obj_body;          /* the object's body (its mass: the weight on the table) */
  int obj_dof;           /* first of the object's x, y, yaw dofs (their frictionloss) */
  int efc_direct;        /* 1: contact forces read from efc_force (elliptic cones, condim 3 everywhere) */
  double mu, r_yaw, g_n; /* the table friction coefficient, its yaw radius, gravity along -z_table */
  const signed char* kind;   /* [g1 * ngeom + g2]: 0 none, +-1 pad on the object, +-2 pad on the table, 3 link */
  const int* link;           /* [g1 * ngeom + g2]: the link's body id where kind is 3 */
  const double* ws_R_b;      /* 3x3 row-major: ws axes from base axes */
  const double* b_p_ws;      /* the ws origin in the base */
} hicgen_cplant_ids;

/* fn, f1, f2 of contact i in its frame (twin._frame_forces) */
static void frame_force(const mjModel* m, const mjData* d, const hicgen_cplant_ids* ids, int i, double f[3]) {
  if (ids->efc_direct) {
    int a = d->contact[i].efc_address;
    if (a < 0) {  /* not in the constraint set (in the margin's gap): no force */
      f[0] = f[1] = f[2] = 0.0;
      return;
    }
    f[0] = d->efc_force[a];
    f[1] = d->efc_force[a + 1];
    f[2] = d->efc_force[a + 2];
  } else {
    mjtNum f6[6];
    mj_contactForce(m, d, i, f6);
    f[0] = f6[0];
    f[1] = f6[1];
    f[2] = f6[2];
  }
}

static int kind_of(const hicgen_cplant_ids* ids, const mjContact* c) {
  int g1 = c->geom[0], g2 = c->geom[1];
  if (g1 < 0 || g2 < 0 || g1 >= ids->ngeom || g2 >= ids->ngeom) return 0;  /* a flex contact: not a geom pair */
  return ids->kind[g1 * ids->ngeom + g2];
}

/* N on the table under the object: m g + the pad-object normal forces (twin.table_normal_force) */
static double table_normal(const mjModel* m, const mjData* d, const hicgen_cplant_ids* ids) {
  double n = m->body_mass[ids->obj_body] * ids->g_n, s = 0.0, f[3];
  int i, any = 0;
  for (i = 0; i < d->ncon; i++) {
    int k = kind_of(ids, &d->contact[i]);
    if (k == 1 || k == -1) {
      frame_force(m, d, ids, i, f);
      s = s + f[0];  /* sum() from 0: 0 + f0 + f1 ... */
      any = 1;
    }
  }
  return any ? n + s : n;
}

/* n physics steps, the table friction of each set from the normal force of the state before it; the first
   uses table_normal when have_normal (twin.physics_steps) */
static void physics_steps(const mjModel* m, mjData* d, int n, int have_normal, double table_normal_in,
                          const hicgen_cplant_ids* ids) {
  mjtNum* fl = m->dof_frictionloss;  /* the model's: the friction is a property of the plant's model copy */
  int a = ids->obj_dof, k;
  for (k = 0; k < n; k++) {
    double normal = (k == 0 && have_normal) ? table_normal_in : table_normal(m, d, ids);
    double f = ids->mu * (normal > 0.0 ? normal : 0.0);
    fl[a] = fl[a + 1] = f;
    fl[a + 2] = f * ids->r_yaw;
    mj_step(m, d);
  }
}

/* out[0..15): t, the contact normal forces (hand-object, hand-table, object-table, the largest link-table),
   the hand's forces on the object and on the table in ws axes, the object's ws position and yaw
   (plant.truth_columns' head); returns the table normal (twin.contact_sums for a table whose axes are the
   world's, TwinPlant._object_ws_tuple) */
static double truth_head(const mjModel* m, const mjData* d, const hicgen_cplant_ids* ids, double t, double* out) {
  double weight = m->body_mass[ids->obj_body] * ids->g_n;
  double hand_object = 0.0, hand_table = 0.0, f_ho[3] = {0.0, 0.0, 0.0}, f_ht[3] = {0.0, 0.0, 0.0};
  double link_max = 0.0, link_sum[64], f[3];
  int link_body[64], n_links = 0, i, j;
  const double *R = ids->ws_R_b, *b_p = ids->b_p_ws, *p = d->xpos + 3 * ids->obj_body, *x = d->xmat + 9 * ids->obj_body;
  for (i = 0; i < d->ncon; i++) {
    const mjContact* c = &d->contact[i];
    int k = kind_of(ids, c);
    if (!k) continue;
    frame_force(m, d, ids, i, f);
    if (k == 3) {  /* a link capsule on the table: its normal forces summed per link, in first-seen order */
      int body = ids->link[c->geom[0] * ids->ngeom + c->geom[1]];
      for (j = 0; j < n_links && link_body[j] != body; j++) {}
      if (j == n_links) {
        if (n_links == 64) continue;  /* more links than any arm: not reached (cplant.py checks nbody) */
        link_body[n_links] = body;
        link_sum[n_links++] = 0.0;
      }
      link_sum[j] = link_sum[j] + f[0];
    } else {
      double sign = (k == 1 || k == 2) ? 1.0 : -1.0, *acc = (k == 1 || k == -1) ? f_ho : f_ht;
      const mjtNum* fr = c->frame;  /* n, t, u */
      if (k == 1 || k == -1) hand_object += f[0]; else hand_table += f[0];
      acc[0] += sign * (f[0] * fr[0] + f[1] * fr[3] + f[2] * fr[6]);
      acc[1] += sign * (f[0] * fr[1] + f[1] * fr[4] + f[2] * fr[7]);
      acc[2] += sign * (f[0] * fr[2] + f[1] * fr[5] + f[2] * fr[8]);
    }
  }
  for (j = 0; j < n_links; j++)
    if (j == 0 || link_sum[j] > link_max) link_max = link_sum[j];
  out[0] = t;
  out[1] = hand_object > 0.0 ? hand_object : 0.0;
  out[2] = hand_table > 0.0 ? hand_table : 0.0;
  out[3] = weight - f_ho[2] > 0.0 ? weight - f_ho[2] : 0.0;
  out[4] = link_max;
  for (j = 0; j < 3; j++) {
    out[5 + j] = f_ho[j];
    out[8 + j] = f_ht[j];
  }
  {
    double px = p[0] - b_p[0], py = p[1] - b_p[1], pz = p[2] - b_p[2];
    double cx = R[0] * x[0] + R[1] * x[3] + R[2] * x[6], cy = R[3] * x[0] + R[4] * x[3] + R[5] * x[6];
    out[11] = R[0] * px + R[1] * py + R[2] * pz;
    out[12] = R[3] * px + R[4] * py + R[5] * pz;
    out[13] = R[6] * px + R[7] * py + R[8] * pz;
    out[14] = (cx != cx || cy != cy) ? NAN : atan2(cy, cx);  /* math.atan2: a NaN argument gives +NaN */
  }
  return weight + hand_object;
}

/* --- one control tick: the controller's step, the torque applied, the log row, the physics steps ---------------

   hicgen.tasks.runner's tick on a TwinPlant without perturbations, from the controller step to the physics steps
   (Stepper.hic / approach, Stepper.read, TwinPlant.apply, RunLog.record_plant_c, TwinPlant.step), in that order
   and with the same arithmetic: the runtime's own functions, called through the pointers of its library. */

typedef uint32_t (*hicgen_hic_fn)(void* c, const double* q, const double* w, const void* ref, double* tau);
typedef uint32_t (*hicgen_approach_fn)(void* c, const double* q, const double* w, double* tau);
typedef void (*hicgen_diag_fn)(const void* c, void* d);

typedef struct {
  /* the controller runtime: hicgen.controller.FastStep's storage and buffers */
  void* ctrl;
  hicgen_hic_fn hic;
  hicgen_approach_fn approach;
  hicgen_diag_fn get_diag;
  const double *q, *w;   /* the measurement the step reads (FastStep.q, .w) */
  const double* ref;     /* the reference struct: 24 doubles (FastStep.ref, the log's ref) */
  double* tau;           /* the controller's torque (FastStep.tau) */
  void* diag;            /* the diagnostics struct */
  int latched_at, ws_F_at, x_at;  /* byte offsets of its latched (uint32), ws_F (3), x (6) */
  /* the plant */
  int n;                 /* joints = actuators, in order */
  const int* qadr;       /* qpos address of each joint */
  const double *tau_lo, *tau_hi;
  double* tau_applied;   /* TwinPlant.tau */
  int decimation;        /* physics steps per tick */
  int e_body, n_tracked;
  const int* tracked;    /* the tracked links' bodies (plant.truth_columns' b_p_<link>) */
} hicgen_tick_spec;

/* np.maximum / np.minimum on float64 arrays: a NaN operand gives that NaN (the first one), and of equal values
   (+0.0 and -0.0) the second, as numpy's vector loops give them */
static double np_max(double a, double b) { return a != a ? a : (b != b ? b : (a > b ? a : b)); }
static double np_min(double a, double b) { return a != a ? a : (b != b ? b : (a < b ? a : b)); }

/* row: the log row of this tick (hicgen.tasks.runlog's layout, TRUTH_SCALARS = 15); returns the step's status */
static uint32_t tick(const mjModel* m, mjData* d, const hicgen_cplant_ids* ids, const hicgen_tick_spec* s,
                     int hic, double phase, double t, double* row) {
  const char* diag = (const char*)s->diag;
  uint32_t st, latched;
  double normal, *out;
  int n = s->n, j;
  st = hic ? s->hic(s->ctrl, s->q, s->w, s->ref, s->tau) : s->approach(s->ctrl, s->q, NULL, s->tau);
  s->get_diag(s->ctrl, s->diag);
  for (j = 0; j < n; j++) {
    double a = np_min(np_max(s->tau[j], s->tau_lo[j]), s->tau_hi[j]);
    s->tau_applied[j] = a;
    d->ctrl[j] = a;
  }
  memcpy(&latched, diag + s->latched_at, sizeof latched);
  row[0] = phase;
  row[1] = (double)st;
  row[2] = (double)latched;
  normal = truth_head(m, d, ids, t, row + 3);
  out = row + 18;
  memcpy(out, s->q, n * sizeof *out), out += n;
  memcpy(out, s->tau, n * sizeof *out), out += n;
  memcpy(out, diag + s->ws_F_at, 3 * sizeof *out), out += 3;
  memcpy(out, diag + s->x_at, 6 * sizeof *out), out += 6;
  memcpy(out, s->ref, 24 * sizeof *out), out += 24;
  for (j = 0; j < n; j++) *out++ = d->qpos[s->qadr[j]];
  memcpy(out, d->xpos + 3 * s->e_body, 3 * sizeof *out), out += 3;
  memcpy(out, d->xmat + 9 * s->e_body, 9 * sizeof *out), out += 9;
  for (j = 0; j < s->n_tracked; j++, out += 3) memcpy(out, d->xpos + 3 * s->tracked[j], 3 * sizeof *out);
  physics_steps(m, d, s->decimation, 1, normal, ids);
  return st;
}

/* --- the entry points (cplant.py): 0, or 1 after a MuJoCo error (hicgen_cplant_error) ------------------------ */

int hicgen_table_normal(const mjModel* m, const mjData* d, const hicgen_cplant_ids* ids, double* normal) {
  GUARDED(*normal = table_normal(m, d, ids));
}

int hicgen_physics_steps(const mjModel* m, mjData* d, int n, int have_normal, double normal,
                         const hicgen_cplant_ids* ids) {
  GUARDED(physics_steps(m, d, n, have_normal, normal, ids));
}

int hicgen_truth_head(const mjModel* m, const mjData* d, const hicgen_cplant_ids* ids, double t, double* out,
                      double* normal) {
  GUARDED(*normal = truth_head(m, d, ids, t, out));
}

int hicgen_tick(const mjModel* m, mjData* d, const hicgen_cplant_ids* ids, const hicgen_tick_spec* s, int hic,
                double phase, double t, double* row, uint32_t* status) {
  GUARDED(*status = tick(m, d, ids, s, hic, phase, t, row));
}
