"""Closed-loop throughput: the MuJoCo twin stepped at 1 kHz with the generated controller in the loop.

Each control period: read q and the F/T sensor, lwr4plus_step_hic through hicgen.controller (the
compiled library), write the torque, mj_step. The robot-side gravity compensation of FRI (the law
leaves G out, config gravity_compensated_by_robot) is emulated with MuJoCo's gravcomp on the arm's
bodies. Scenario: tool down 5 mm above the object, hold the pose on x, y and the attitude, force
control on z (F_des = -5 N: the hand goes down, touches the object and presses), so contacts are
part of the cost. Reports simulated seconds per wall second and where the wall time goes.
"""

from __future__ import annotations

import time

import numpy as np


def run(cfg, ctrl, sim_seconds: float = 3.0) -> dict:
    import mujoco

    from hicgen.sim import twin

    from hicgen.ik import solve_ik

    scene = twin.SceneParams()
    model = twin.build_model(cfg, scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
    data = mujoco.MjData(model)
    qadr = twin.joint_qpos_adr(model)
    f_adr, t_adr = twin.ft_sensor_adr(model)
    q0 = solve_ik(cfg, (*scene.object_xy_ws, scene.object_size[2] + 0.005), np.eye(3), np.array(cfg.q_home),
                  np.random.default_rng(0))
    data.qpos[qadr] = q0
    mujoco.mj_forward(model, data)

    # the payload the F/T calibration finds (the twin's hand, no sensor bias here)
    site = model.site(twin.FT_SITE)
    mass = float(model.body_subtreemass[site.bodyid[0]])
    R = data.site_xmat[site.id].reshape(3, 3)
    com = R.T @ (data.subtree_com[site.bodyid[0]] - data.site_xpos[site.id])
    rt = ctrl.runtime({"theta_ft": np.r_[mass, mass * com, np.zeros(6)]})
    x_des = ctrl.law.forward_kinematics(q=q0)["x"]
    F_des, s = np.array([0.0, 0.0, -5.0]), np.array([0.0, 0.0, 1.0])
    steps = int(round(sim_seconds / model.opt.timestep))
    t_ctrl = t_phys = 0.0
    status_or, ws_F_z = 0, []
    t0 = time.perf_counter()
    for _ in range(steps):
        a = time.perf_counter()
        w_meas = twin.ft_reading_to_w_meas(data.sensordata[f_adr], data.sensordata[t_adr])
        tau, st = rt.step_hic(data.qpos[qadr], w_meas, x_des, F_des=F_des, s=s)
        data.ctrl[:] = tau
        b = time.perf_counter()
        mujoco.mj_step(model, data)
        c = time.perf_counter()
        t_ctrl += b - a
        t_phys += c - b
        status_or |= st
    wall = time.perf_counter() - t0
    sim = steps * model.opt.timestep
    diag = rt.diagnostics()
    return dict(
        measured=True, simulated_s=sim, wall_s=wall, sim_s_per_wall_s=sim / wall, control_rate_hz=1.0 / model.opt.timestep,
        per_step_us=dict(total=wall / steps * 1e6, controller_python_call=t_ctrl / steps * 1e6,
                         mj_step=t_phys / steps * 1e6, loop_other=(wall - t_ctrl - t_phys) / steps * 1e6),
        scenario="tool down 5 mm above the object, pose hold on x, y, attitude; force control on z, F_des = -5 N",
        final_ws_F=list(map(float, diag["ws_F"])), final_x_error=list(map(float, diag["x"] - x_des)),
        status_or=status_or, status_bits=ctrl.decode_status(status_or), n_contacts_final=int(data.ncon),
        notes="F/T payload set to the twin's hand (what the calibration finds); sensor without noise or bias",
    )
