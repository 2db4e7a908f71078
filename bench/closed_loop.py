"""Closed-loop throughput: the MuJoCo twin stepped at 1 kHz with the generated controller in the loop.

Each control period: read q and the F/T sensor, lwr4plus_step_hic through hicgen.controller (the
compiled library), write the torque, mj_step. The robot-side gravity compensation of FRI (the law
leaves G out, config gravity_compensated_by_robot) is emulated with MuJoCo's gravcomp on the arm's
bodies. Scenario: tool down 5 mm above the object, hold the pose on x, y and the attitude, force
control on z (F_des = -5 N: the hand goes down, touches the object and presses), so contacts are
part of the cost. Reports simulated seconds per wall second and where the wall time goes.

`plain_c` runs the same scenario in bench/plain_loop.c: MuJoCo's C API and the generated runtime
linked statically, no Python in the loop.
"""

from __future__ import annotations

import time

import numpy as np


def _scenario(cfg, ctrl):
    """(spec, model, data at q0, qpos addresses, F/T sensordata addresses, q0, theta_ft, x_des, F_des, s)."""
    import mujoco

    from hicgen.sim import twin
    from hicgen.ik import solve_ik

    scene = twin.SceneParams()
    spec = twin.build_spec(cfg, scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
    model = spec.compile()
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
    theta = np.r_[mass, mass * com, np.zeros(6)]
    x_des = ctrl.law.forward_kinematics(q=q0)["x"]
    return spec, model, data, qadr, (f_adr, t_adr), q0, theta, x_des, np.array([0.0, 0.0, -5.0]), np.array([0.0, 0.0, 1.0])


def run(cfg, ctrl, sim_seconds: float = 3.0) -> dict:
    import mujoco

    from hicgen.sim import twin

    _, model, data, qadr, (f_adr, t_adr), q0, theta, x_des, F_des, s = _scenario(cfg, ctrl)
    rt = ctrl.runtime({"theta_ft": theta})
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


def plain_c(cfg, ctrl, gen_dir, lib_dir, work_dir, sim_seconds: float = 10.0) -> dict:
    """The same scenario in bench/plain_loop.c (MuJoCo C API + the generated runtime, static): steps per second."""
    import subprocess
    import sysconfig
    from pathlib import Path

    spec, model, _, qadr, (f_adr, t_adr), q0, theta, x_des, F_des, s = _scenario(cfg, ctrl)
    work = Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    scene, setup, exe, out = work / "loop_scene.xml", work / "loop_setup.txt", work / "plain_loop", work / "plain_loop.json"
    scene.write_text(spec.to_xml())
    nums = [len(qadr), *map(int, qadr), f_adr.start, t_adr.start, *map(repr, map(float, q0)), *map(repr, map(float, theta)),
            *map(repr, map(float, x_des)), *map(repr, map(float, F_des)), *map(repr, map(float, s))]
    setup.write_text(" ".join(map(str, nums)) + "\n")
    mj = Path(sysconfig.get_paths()["purelib"]) / "mujoco"
    P = ctrl.manifest["prefix"]
    src = Path(__file__).with_name("plain_loop.c")
    subprocess.run(["gcc", "-std=gnu11", "-O2", "-Wall", "-Wextra", f"-DHICGEN_P={P}", f'-DHICGEN_HEADER="{P}.h"',
                    f"-I{gen_dir}", f"-I{mj / 'include'}", "-o", str(exe), str(src), str(Path(lib_dir) / f"libhicgen_{P}.a"),
                    str(next(mj.glob("libmujoco.so*"))), f"-Wl,-rpath,{mj}", "-lm"], check=True)
    subprocess.run([str(exe), str(scene), str(setup), str(sim_seconds), str(out)], check=True)
    import json

    res = json.loads(out.read_text())
    res.update(measured=True, scenario="as the Python closed loop", status_bits=ctrl.decode_status(res["status_or"]),
               note="generated library -O2 (static), plain_loop.c -O2, MuJoCo from the wheel")
    return res
