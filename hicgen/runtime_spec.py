"""The C runtime's interface in one place: parameters (units, bounds, origin), the HIC reference,
the diagnostics record, the status bits with their reactions, and the ABI version.

Rendered into the generated header and C checks (hicgen/codegen), the manifest, and the ctypes
wrapper (hicgen/controller.py reads it back from the manifest); config.py range-checks the robot
config's [controller] table against the same bounds. Pure data: imports nothing of hicgen.
"""

from __future__ import annotations

import dataclasses
import math

ABI_VERSION = 4  # bump on any change of the C structs, function signatures or status bits

# A bound is a number, or the name of a per-joint vector of the robot model (resolved per robot at
# generation): "q_lower", "q_upper" (URDF position limits), "qd_limit" (URDF velocity limits),
# "torque_limits" (config robot.torque_limits).
Bound = float | str


@dataclasses.dataclass(frozen=True)
class Param:
    """One runtime parameter: a double or a fixed-size double array of the C params struct."""

    name: str
    size: int | str               # an int, or "n" (number of joints)
    unit: str
    lower: Bound | tuple[Bound, ...]   # inclusive; a tuple gives one bound per element
    upper: Bound | tuple[Bound, ...]
    doc: str
    origin: str = "controller"    # "controller": robot.toml [controller]; "robot": the model (overridable
    #                               in [controller]); "calibration": set at run time (payload estimate)
    null_task: str | None = None  # only present for this null-space task ("posture", "elbow")
    default: float | tuple[float, ...] | None = None  # used when [controller] omits it (None: required)

    def length(self, n: int) -> int:
        return n if self.size == "n" else int(self.size)


INF = math.inf

PARAMS: tuple[Param, ...] = (
    Param("dt", 1, "s", 1e-4, 0.1, "control period", default=1e-3),
    Param("velocity_cutoff_hz", 1, "Hz", 0.5, 500.0,
          "bandwidth of the joint velocity observer (critically damped alpha-beta filter on q)", default=80.0),
    Param("K", 6, "1/s^2", 0.0, 1e5, "impedance stiffness x, y, z, psi, theta, phi (per unit apparent mass)", default=(1200.0,) * 6),
    Param("D", 6, "1/s", 0.0, 1e3, "impedance damping x, y, z, psi, theta, phi", default=(50.0,) * 6),
    Param("c", 3, "1/kg", 0.0, 100.0, "inverse apparent mass on the measured force x, y, z (the seed's -F term; "
          "default: min(1, 0.7/Lambda) of the hand at q_home, axis by axis: c Lambda < 1 on a stuck contact)",
          origin="robot"),
    Param("K_f", 3, "m/(N s^2)", 0.0, 10.0, "direct force gain x, y, z", default=(0.07,) * 3),
    Param("B_f", 3, "1/s", 0.0, 1e3, "force-loop velocity damping x, y, z", default=(45.0,) * 3),
    # null space, joint posture task: gamma_0 = B (null_K (null_q - q) - null_D qd)
    Param("null_q", "n", "rad", "q_lower", "q_upper", "posture the null space pulls toward (default: robot.q_home)", origin="robot", null_task="posture"),
    Param("null_K", "n", "1/s^2", 0.0, 1e3, "null-space posture stiffness (joint accelerations)", null_task="posture", default=10.0),
    Param("null_D", "n", "1/s", 0.0, 1e2, "null-space joint damping", null_task="posture", default=5.0),
    # null space, the seed's elbow task: link-4 altitude and link-5 third ZYX angle
    Param("null_k_z", 1, "N/m", 0.0, 1e4, "stiffness of the position frame's altitude", null_task="elbow"),
    Param("null_k_att", 1, "Nm/rad", 0.0, 1e3, "stiffness of the attitude frame's third ZYX angle", null_task="elbow"),
    Param("null_k_d", 1, "N s/m, Nm s/rad", 0.0, 1e3, "damping of the null-space task velocities", null_task="elbow"),
    Param("null_z_offset", 1, "m", -2.0, 2.0, "altitude of the position frame above E", null_task="elbow"),
    Param("null_phi_des", 1, "rad", -math.pi, math.pi, "target of the attitude frame's third ZYX angle", null_task="elbow"),
    Param("approach_K_p", "n", "1/s^2", 0.0, 1e5, "approach joint stiffness", default=400.0),
    Param("approach_K_d", "n", "1/s", 0.0, 1e3, "approach joint damping", default=40.0),
    Param("ft_cutoff_hz", 1, "Hz", 0.0, 500.0, "first-order low-pass of the F/T reading, 0 = off", default=0.0),
    Param("tau_rate_max", 1, "Nm/s", 10.0, 1e7, "torque rate limit of the control output (not of braking)", default=1000.0),
    Param("tau_max", "n", "Nm", 1e-3, "torque_limits", "saturation of the output (at most the robot's limits)",
          origin="robot"),
    Param("cos_min", 1, "1", 1e-3, 0.5, "Euler guard: cos(theta) of E under this is a fault", default=0.05),
    Param("pivot_min", 1, "1/kg", 1e-12, 1.0, "LDL pivot of J_S B^-1 J_S^T under which it is raised (the damped law)", default=1e-6),
    Param("mu_fallback", 1, "1/kg", 1e-9, 1.0, "value a short LDL pivot of J_S B^-1 J_S^T is raised to, at least", default=1e-3),
    Param("s_rate", 1, "1/s", 0.01, 1e3, "rate of the force/position selection s", default=2.0),
    Param("safe_damping", 1, "1/s", 1.0, 1e3, "joint braking gain of the BRAKE reaction", default=20.0),
    Param("joint_viscous", "n", "Nm s/rad", 0.0, 1e3, "viscous joint friction compensated by the runtime",
          origin="robot"),
    # plausibility checks and reflexes
    Param("q_min", "n", "rad", "q_lower", "q_upper", "lower joint position limit", origin="robot"),
    Param("q_max", "n", "rad", "q_lower", "q_upper", "upper joint position limit", origin="robot"),
    Param("q_margin", 1, "rad", 0.0, 0.5, "tolerance beyond q_min/q_max before JOINT_LIMIT", default=0.05),
    Param("qd_max", "n", "rad/s", 1e-3, "qd_limit", "joint speed limit (VELOCITY_LIMIT)", origin="robot"),
    Param("q_jump_max", 1, "rad", 1e-5, 1.0, "largest accepted deviation of a q sample from the observer's prediction", default=0.005),
    Param("q_reject_max", 1, "samples", 0.0, 100.0, "consecutive rejected q samples before Q_INVALID", default=3.0),
    Param("F_contact_max", 1, "N", 0.1, 1e4, "contact force reflex threshold (norm of the compensated force)", default=25.0),
    Param("tau_contact_max", 1, "Nm", 0.01, 1e3, "contact torque reflex threshold (norm, at S)", default=5.0),
    Param("F_des_max", 1, "N", 0.0, 1e3, "largest commanded force (norm of F_des)", default=30.0),
    Param("ref_x_max", 1, "m", 0.01, 100.0, "largest distance of x_des from the ws origin (angles: 4 pi)", default=2.0),
    Param("ref_xd_max", 1, "m/s, rad/s", 0.0, 100.0, "largest element of xd_des", default=2.0),
    Param("ref_xdd_max", 1, "m/s^2, rad/s^2", 0.0, 1e4, "largest element of xdd_des", default=100.0),
    Param("ft_range", 6, "N, Nm", 1e-3, 1e5, "F/T measuring range: a reading at or beyond it is saturated", default=(290.0, 290.0, 580.0, 10.0, 10.0, 10.0)),
    Param("ft_jump_max", 6, "N, Nm", 1e-3, 1e5, "largest accepted change of the F/T reading per sample", default=(100.0, 100.0, 100.0, 5.0, 5.0, 5.0)),
    Param("ft_stale_samples", 1, "samples", 2.0, 1e4, "bit-identical consecutive readings that make the sensor stale", default=5.0),
    Param("ft_timeout_samples", 1, "samples", 1.0, 1e5, "consecutive invalid F/T samples before FT_INVALID", default=100.0),
    Param("retract_distance", 1, "m", 0.0, 0.2, "RETRACT: distance along the table normal", default=0.03),
    Param("retract_time", 1, "s", 0.05, 10.0, "RETRACT: duration of the move", default=0.6),
    Param("contact_lost_force", 1, "N", 0.0, 100.0, "force-controlled axis: measured |F| under this is no contact", default=0.5),
    Param("contact_lost_time", 1, "s", 0.0, 10.0, "how long no contact lasts before CONTACT_LOST", default=0.05),
    # calibration: [m, m c (3), b_f (3), b_tau (3)] of the payload past S (hicgen.ft_calibration)
    Param("theta_ft", 10, "kg, kg m, N, Nm", (0.0, -100.0, -100.0, -100.0, -1e4, -1e4, -1e4, -1e3, -1e3, -1e3),
          (100.0, 100.0, 100.0, 100.0, 1e4, 1e4, 1e4, 1e3, 1e3, 1e3),
          "F/T payload estimate: mass, mass x CoM (S axes), force and torque bias; 0 = uncalibrated",
          origin="calibration"),
)

@dataclasses.dataclass(frozen=True)
class Constraint:
    """A condition between parameters; `param` is the one an error blames."""

    param: str
    c_expr: str              # C over `p->` (index `i` when per_joint)
    check: object            # Python predicate over {name: np.ndarray}
    doc: str
    per_joint: bool = False


CONSTRAINTS = (
    Constraint("velocity_cutoff_hz", "p->velocity_cutoff_hz * p->dt <= 0.3",
               lambda p: p["velocity_cutoff_hz"][0] * p["dt"][0] <= 0.3,
               "velocity_cutoff_hz must be at most 0.3 / dt (the observer stays well damped)"),
    Constraint("ft_cutoff_hz", "p->ft_cutoff_hz * p->dt <= 0.5", lambda p: p["ft_cutoff_hz"][0] * p["dt"][0] <= 0.5,
               "ft_cutoff_hz must be at most the Nyquist rate 1 / (2 dt)"),
    Constraint("q_max", "p->q_min[i] < p->q_max[i]", lambda p: bool((p["q_min"] < p["q_max"]).all()),
               "q_max must be above q_min on every joint", per_joint=True),
)


def params_for(null_task: str) -> tuple[Param, ...]:
    """The parameters of a controller whose null-space task is `null_task`, in struct order."""
    return tuple(p for p in PARAMS if p.null_task in (None, null_task))


@dataclasses.dataclass(frozen=True)
class Field:
    """A field of a C struct the runtime exchanges: the HIC reference or the diagnostics."""

    name: str
    size: int | str
    ctype: str  # "double" or "uint32_t"
    doc: str

    def length(self, n: int) -> int:
        return n if self.size == "n" else int(self.size)


HIC_REF = (
    Field("x_des", 6, "double", "pose reference [ws_p_E (m); psi, theta, phi (rad)]"),
    Field("xd_des", 6, "double", "rate reference (m/s, rad/s of the ZYX angles)"),
    Field("xdd_des", 6, "double", "acceleration reference"),
    Field("F_des", 3, "double", "force the hand exerts, ws axes (N): F_des[2] < 0 presses down"),
    Field("s", 3, "double", "selection x, y, z in [0, 1]: 1 = force-controlled (ramped at s_rate)"),
)

DIAGNOSTICS = (
    Field("status", 1, "uint32_t", "status bits of the last step"),
    Field("latched", 1, "uint32_t", "faults held since the last clear_faults"),
    Field("reaction", 1, "uint32_t", "reaction running: 0 none, 1 hold, 2 retract, 3 brake, 4 zero torque"),
    Field("q_rejected", 1, "uint32_t", "consecutive rejected q samples"),
    Field("ft_invalid", 1, "uint32_t", "consecutive invalid F/T samples"),
    Field("tare_remaining", 1, "uint32_t", "samples left in a running F/T re-tare"),
    Field("have_state", 1, "uint32_t", "1 once a finite joint sample has been seen since init/clear_faults "
                                        "(before that, braking has no state: zero torque)"),
    Field("q", "n", "double", "joint positions used by the last step (the sample, or the observer's prediction)"),
    Field("qd", "n", "double", "joint velocity estimate"),
    Field("tau", "n", "double", "last output torque"),
    Field("w_S", 6, "double", "compensated contact wrench at S, base axes"),
    Field("ws_F", 3, "double", "contact force in ws (N)"),
    Field("x", 6, "double", "operational state of E in ws"),
    Field("xd", 6, "double", "its rate"),
    Field("a_cmd", 6, "double", "outer-loop acceleration command"),
    Field("s", 3, "double", "ramped selection"),
    Field("pivot_min", 1, "double", "smallest LDL pivot of J_S B^-1 J_S^T"),
    Field("cos_theta", 1, "double", "cos(theta) of E's ZYX angles"),
    Field("cos_theta_null", 1, "double", "cos(theta) of the null-space attitude frame (1 without one)"),
)

# Reactions, in increasing severity: the runtime runs the most severe one any latched fault asks for.
REACTIONS = ("NONE", "HOLD", "RETRACT", "BRAKE", "ZERO")
REACTION_DOC = {
    "NONE": "no reaction",
    "HOLD": "HIC position control at the pose where the reaction began, no force control, no F/T feedback "
            "when the sensor is at fault (approach phase: BRAKE)",
    "RETRACT": "HOLD, moving retract_distance up the table normal in retract_time (approach phase: BRAKE)",
    "BRAKE": "joint-space braking tau = C qd [+ G] - B safe_damping qd from the last valid state, not rate-limited",
    "ZERO": "zero torque: the runtime has no valid parameters (not initialised); the only zero-torque case",
}


@dataclasses.dataclass(frozen=True)
class StatusBit:
    name: str
    bit: int
    reaction: str | None  # a fault's reaction; None for warnings and flags
    doc: str


STATUS_BITS = (
    # faults: latched until clear_faults, answered by their reaction
    StatusBit("NOT_INITIALIZED", 0, "ZERO", "step before a successful init"),
    StatusBit("BAD_PARAMS", 1, "ZERO", "init with a parameter outside its range (see bad_param)"),
    StatusBit("WORK_SIZE", 2, "ZERO", "casadi work arrays larger than generated"),
    StatusBit("Q_INVALID", 3, "BRAKE", "non-finite q, or more than q_reject_max consecutive rejected samples"),
    StatusBit("JOINT_LIMIT", 4, "BRAKE", "q beyond [q_min - q_margin, q_max + q_margin]"),
    StatusBit("VELOCITY_LIMIT", 5, "BRAKE", "joint velocity estimate beyond qd_max"),
    StatusBit("REF_INVALID", 6, "HOLD", "reference non-finite or beyond ref_x_max, ref_xd_max, ref_xdd_max"),
    StatusBit("NO_TRAJECTORY", 7, "BRAKE", "approach step without approach_start"),
    StatusBit("FT_INVALID", 8, "RETRACT", "F/T reading invalid for more than ft_timeout_samples"),
    StatusBit("CONTACT_FORCE_LIMIT", 9, "RETRACT", "compensated contact force or torque beyond its limit"),
    StatusBit("F_DES_LIMIT", 10, "HOLD", "commanded force beyond F_des_max"),
    StatusBit("EULER_SINGULAR", 11, "BRAKE", "cos(theta) of E under cos_min (ZYX singularity)"),
    StatusBit("NONFINITE_OUTPUT", 12, "BRAKE", "the law produced a non-finite torque"),
    StatusBit("LAW_SELFTEST", 13, "ZERO", "init: the law's outputs on its built-in inputs differ from the "
                                          "graph's beyond SELFTEST_TOL (see law_selftest)"),
    # warnings: this step only
    StatusBit("DAMPED_FALLBACK", 16, None, "LDL pivot under pivot_min: the damped law was used"),
    StatusBit("NULL_EULER_SINGULAR", 17, None, "null-space attitude frame near its ZYX singularity (guarded)"),
    StatusBit("TORQUE_SATURATED", 18, None, "torque clipped at tau_max"),
    StatusBit("TORQUE_RATE_LIMITED", 19, None, "torque change clipped at tau_rate_max dt"),
    StatusBit("Q_SAMPLE_REJECTED", 20, None, "q sample off the observer's prediction: the prediction was used"),
    StatusBit("FT_SAMPLE_REJECTED", 21, None, "F/T sample invalid (non-finite, zero, saturated, jumping or "
                                             "stale): the last valid reading was used"),
    StatusBit("CONTACT_LOST", 22, None, "force-controlled axis without contact for contact_lost_time"),
    StatusBit("PAYLOAD_UNCALIBRATED", 23, None, "theta_ft is zero: the hand's weight reads as contact force; "
                                               "contact reflexes are off"),
    StatusBit("TARE_ACTIVE", 24, None, "an F/T re-tare is collecting samples"),
    StatusBit("FAULT_LATCHED", 31, None, "a latched fault's reaction is running (until clear_faults)"),
)

FAULT_MASK = 0x0000FFFF

# The law's self-test (<P>_law_selftest, run by <P>_init): each law function on one set of inputs, its outputs
# against the .casadi graph's (casadi's VM at generation) as |a - b| / (1 + |b|). 0 when the build computes
# the graph's operations as written; an ulp here and there for a build that rounds differently (FMA
# contraction, x87); far above for a law object of another generation, a reassociating or approximating build.
SELFTEST_TOL = 1e-9
SELFTEST_SEED = 20260413


def fault_reaction(bits: int) -> str:
    """The reaction the runtime runs for a set of latched fault bits (the most severe)."""
    out = "NONE"
    for b in STATUS_BITS:
        if b.reaction and bits & (1 << b.bit) and REACTIONS.index(b.reaction) > REACTIONS.index(out):
            out = b.reaction
    return out
