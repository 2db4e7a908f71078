"""Phase builders every contact task shares: F/T calibration poses, approach, HIC hold, re-tare in
the air, guarded touch (bounded-speed descent until the measured force crosses a threshold, then force
control from the measured force), press, unload, lift, and the safe reactions (issue 10)."""

from __future__ import annotations

import numpy as np

from hicgen.robot import Robot
from hicgen.tasks import gain_design, guards
from hicgen.tasks.blocks import (FORCE_Z, POSITION, AxisMove, Hic, Hold, JointMove, Press, PressRamp, SpeedMove,
                                 from_measured, from_ref, from_ref_pressing, from_ref_z_measured)
from hicgen.tasks.calibration_poses import choose_calibration_poses
from hicgen.tasks.ft_calibration import PayloadCalibration, retare
from hicgen.tasks.geometry import Rz
from hicgen.tasks.params import ContactTaskParams
from hicgen.tasks.phases import NEXT, Phase, goto, retreat


def s_ramp_time(rt_params: dict) -> float:
    """Time the runtime takes to ramp a selection from 0 to 1 (s)."""
    return 1.0 / float(np.asarray(rt_params["s_rate"]).reshape(-1)[0])


def check(p: ContactTaskParams, rt_params: dict) -> None:
    """Parameter consistency a task relies on; errors name the field."""
    if p.press_time < s_ramp_time(rt_params) - 1e-12:
        raise ValueError(f"task param press_time = {p.press_time} s is shorter than the selection ramp "
                         f"1/s_rate = {s_ramp_time(rt_params)} s")
    if p.touch_force >= p.F_des or p.N_light >= p.F_des:
        raise ValueError("task params touch_force and N_light (N) must be below F_des")
    if not 0.0 <= p.ft_damping <= 1.0:
        raise ValueError(f"task param ft_damping = {p.ft_damping} must be in [0, 1] (a fraction of B_f)")
    if not (p.q_noise_high > 0 and p.velocity_cutoff_contact_hz > 0):
        raise ValueError(f"task params q_noise_high = {p.q_noise_high} rad and velocity_cutoff_contact_hz = "
                         f"{p.velocity_cutoff_contact_hz} Hz must be > 0")
    if not p.ft_damping_cutoff_hz > 0 or not p.k_e_nominal >= 0:
        raise ValueError(f"task params ft_damping_cutoff_hz = {p.ft_damping_cutoff_hz} Hz must be > 0 and "
                         f"k_e_nominal = {p.k_e_nominal} N/m >= 0")
    for name in ("F_des", "touch_speed", "touch_clearance", "touch_overtravel", "hover", "retare_time"):
        if not getattr(p, name) > 0:
            raise ValueError(f"task param {name} must be > 0, got {getattr(p, name)}")


def joint_move_time(setup, q_from, q_to, T_min: float, fraction: float = 0.8) -> float:
    """T_min, or longer so that the quintic's peak speed 1.875 |dq| / T stays under `fraction` of the
    joint speed limits (the runtime refuses a trajectory beyond qd_max: approach_start)."""
    qd_max = np.asarray(setup.params["qd_max"], float)
    dq = np.abs(np.asarray(q_to, float) - np.asarray(q_from, float))
    return max(float(T_min), float(np.max(1.875 * dq / (fraction * qd_max))))


def start_pose(setup, p: ContactTaskParams, rng) -> np.ndarray:
    """Tool down over the object at the calibration height: where every run starts."""
    g = setup.geometry
    return setup.ik.solve(np.r_[g.object_xy_ws, p.calibration.height], Rz(g.tool_yaw),
                          Robot.of(setup.cfg).q_home, rng)  # (robots branch) the Robot's: mid-range when unset


def calibration_phases(setup, p: ContactTaskParams, q_start, rng, dt: float) -> list[Phase]:
    """Joint moves to the chosen static poses, readings averaged per pose, least squares, set_params."""
    cp = p.calibration
    poses, cond = choose_calibration_poses(setup.model, setup.ws, setup.geometry, setup.chain_frames,
                                           setup.cfg.frames.sensor, q_start, cp.poses, rng, cp.spread,
                                           cp.candidates, cp.clearance, cp.joint_margin)
    phases, prev = [], np.asarray(q_start, float)
    for i, q in enumerate(poses):
        T = joint_move_time(setup, prev, q, max(cp.move_time, float(np.max(np.abs(q - prev))) / cp.joint_speed))
        prev = q
        t_sample = T + cp.settle

        def enter(ctx, i=i):
            if i == 0:
                ctx.vars["calibration"] = PayloadCalibration(ctx.setup.s_g)
            ctx.vars["samples"] = []

        def collect(t, m, ctx, t_sample=t_sample):
            if t >= t_sample - 1e-9 and len(ctx.vars["samples"]) < cp.samples:
                ctx.vars["samples"].append((m.q.copy(), m.w_meas.copy()))

        def average(ctx, last=i == len(poses) - 1):
            qs, ws = zip(*ctx.vars["samples"])
            ctx.vars["calibration"].add(np.mean(qs, axis=0), np.mean(ws, axis=0))
            if last:
                est = ctx.vars["calibration"].solve()
                ctx.results["calibration"] = dict(poses=len(poses), theta=est.theta, mass=est.mass, com=est.com,
                                                  bias=est.bias, residual_rms=est.residual_rms,
                                                  condition=est.condition, condition_planned=cond)
                set_params(ctx, theta_ft=est.theta)

        phases.append(Phase(f"calibration {i}", JointMove(q, T), t_sample + cp.samples * dt, {"calibration"},
                            on_enter=(enter,), on_tick=(collect,), on_exit=(average,)))
    return phases


def set_params(ctx, **changes) -> None:
    st = ctx.rt.set_params(**changes)
    if st:
        raise RuntimeError(f"controller refused {sorted(changes)}: {ctx.rt.ctrl.decode_status(st)}")


def approach_phases(setup, p: ContactTaskParams, ws_target, q_near, rng, q_from=None) -> list[Phase]:
    """IK at the hover pose (tool down, the task's yaw), the approach law's quintic from q_from (default
    q_near; from elsewhere via q_near) within the joint speed limits, then a HIC hold."""
    R = Rz(setup.geometry.tool_yaw)
    q_f = setup.ik.solve(ws_target, R, q_near, rng)
    via = []
    if q_from is not None and not np.allclose(q_from, q_near):
        # (robots branch) back to q_near (tool down over the target, clear of the table) first: the direct
        # joint path from a calibration pose can sweep the hand low over the table (Panda, seed 4: E 8.6 mm
        # above it on the way to a 33 mm hover, a 50 N hit of the pad)
        T0 = joint_move_time(setup, q_from, q_near, p.approach_time)
        via, q_from = [Phase("approach via start", JointMove(np.asarray(q_near, float), T0), T0, {"approach"})], None
    T = joint_move_time(setup, q_near if q_from is None else q_from, q_f, p.approach_time)

    def note(ctx):
        ctx.results["approach_target"] = dict(position=np.asarray(ws_target, float), attitude=setup.geometry.attitude())

    return via + [Phase("approach", JointMove(q_f, T), T + p.approach_settle, {"approach"},
                        on_enter=(note,)),
                  Phase("hic hold", Hic(Hold(from_measured)), p.hic_settle, {"free"})]


def retare_phase(p: ContactTaskParams) -> Phase:
    """Hold in the air, average the raw reading, and move the payload's bias so that it compensates to
    zero there (ft_calibration.retare); the contact follows at the same tool attitude."""

    def enter(ctx):
        ctx.vars["samples"] = []

    def collect(t, m, ctx):
        ctx.vars["samples"].append((m.q.copy(), m.w_meas.copy()))

    def apply(ctx):
        qs, ws = zip(*ctx.vars["samples"])
        theta0 = np.asarray(ctx.rt.params["theta_ft"], float)
        theta = retare(theta0, ctx.setup.s_g(np.mean(qs, axis=0)), np.mean(ws, axis=0), torque=p.retare_torque)
        ctx.results["retare"] = dict(bias_change=theta[4:10] - theta0[4:10], samples=len(qs))
        set_params(ctx, theta_ft=theta)

    return Phase("retare", Hic(Hold()), p.retare_time, {"free", "retare"}, on_enter=(enter,), on_tick=(collect,),
                 on_exit=(apply,))


def touch_phases(p: ContactTaskParams, z_surface: float) -> list[Phase]:
    """Descend to touch_clearance above the expected surface, then the guarded touch at touch_speed
    toward touch_overtravel below it until the measured normal force exceeds touch_force; z then goes
    to force control from the measured force (press ramp: the z reference moves to where the position
    law holds that force, so both laws agree at the switch while the runtime ramps s). With
    p.gain_design the identification press of hicgen.tasks.gain_design comes between touch and ramp."""
    z_pre = z_surface + p.touch_clearance
    identify = gain_design.identification_phases(p, set_params) if p.gain_design else []  # gain design hook
    contact = guards.force_above(p.touch_force, goto(identify[0].name if identify else "press ramp"),
                                 name="early_contact", samples=p.touch_samples)

    def note_contact(ctx):
        ctx.vars["N_contact"] = ctx.normal_force()
        ctx.results["touch"] = dict(z_ref=float(ctx.ref[2]), z_measured=float(ctx.d.x[2]),
                                    N_contact=ctx.vars["N_contact"], z_expected=z_surface)

    travel = p.touch_clearance + p.touch_overtravel
    return [
        Phase("descend", Hic(AxisMove(2, lambda ctx: z_pre - from_ref(ctx)[2], p.descend_time)), p.descend_time,
              {"free", "descend"}, guards=(contact,), on_exit=(note_contact,)),
        Phase("touch", Hic(SpeedMove(2, -travel, p.touch_speed)), travel / p.touch_speed, {"touch"},
              guards=(guards.force_above(p.touch_force, NEXT, name="touch_force", samples=p.touch_samples),),
              on_timeout=retreat("no_contact"),
              on_exit=(note_contact,)),
        *identify,  # gain design (hicgen.tasks.gain_design): identification press, K_f and B_f set before the ramp
        Phase("press ramp", Hic(Hold(from_ref_pressing), PressRamp(lambda ctx: ctx.vars["N_contact"], p.F_des,
                                                                   p.press_time), FORCE_Z),
              p.press_time + p.press_settle, {"contact", "press_ramp"}),
    ]


def lost(p: ContactTaskParams):
    """Contact lost while pressing: a safe retreat and the named failure."""
    return guards.contact_lost(p.F_des, p.contact_lost_fraction, p.contact_lost_time, retreat("contact_lost"))


def press_phases(p: ContactTaskParams) -> list[Phase]:
    phases = [Phase("press", Hic(Hold(), Press(p.F_des), FORCE_Z), p.hold_time, {"contact", "press", "steady"},
                    guards=(lost(p),))]
    if p.F_step is not None:  # the seed's force set-point scenario: a step up and back
        phases += [Phase("step up", Hic(Hold(), Press(p.F_step), FORCE_Z), p.step_time, {"contact", "step"}),
                   Phase("step back", Hic(Hold(), Press(p.F_des), FORCE_Z), p.step_time, {"contact", "step"})]
    return phases


def leave_phases(p: ContactTaskParams, rt_params: dict) -> list[Phase]:
    """Unload to a light touch, then z back to position control where E is, wait for the selection
    ramp, lift."""
    ramp = s_ramp_time(rt_params)
    return [
        Phase("unload", Hic(Hold(), PressRamp(p.F_des, p.N_light, p.unload_time), FORCE_Z),
              p.unload_time + p.unload_settle, {"contact", "unload"}),
        Phase("lift", Hic(AxisMove(2, p.lift, p.lift_time, anchor=from_ref_z_measured, delay=ramp), Press(p.N_light)),
              ramp + p.lift_time + p.lift_settle, {"lift"}),
    ]


def reactions(p: ContactTaskParams) -> dict[str, tuple[Phase, ...]]:
    """retreat: position control where E is, straight up; hold: position control where E is."""
    return {"retreat": (Phase("retreat", Hic(AxisMove(2, p.retreat_height, p.retreat_time, anchor=from_ref_z_measured),
                                             Press(0.0), POSITION), p.retreat_time + p.lift_settle, {"reaction"}),),
            "hold": (Phase("hold", Hic(Hold(from_ref_z_measured), Press(0.0), POSITION), p.retreat_time,
                           {"reaction"}),)}
