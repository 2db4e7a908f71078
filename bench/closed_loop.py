"""Closed-loop throughput: the MuJoCo twin stepped at 1 kHz with the generated runtime in the loop.

Python: hicgen.sim.plant.TwinPlant (the plant the tasks run on: F/T sensor model with noise and bias,
FRI emulation, the object-table friction from the normal force) and the runtime through
hicgen.tasks.stepper.Stepper (Runtime.fast(): buffers bound once), without logging: read, step_hic,
apply, step. Scenario: tool down 5 mm above the object of the config's task geometry, hold the pose on x,
y and the attitude, force control on z (F_des = -5 N: the hand goes down, touches the object and
presses), so contacts are part of the cost; theta_ft = the twin's true payload and sensor bias (what
the calibration finds). Reports simulated seconds per wall second and where the wall time goes.

`fused` runs it as the demo's runner does: plant.read in Python, then the controller step, the clamp, the log
row and the physics steps in one C call (TwinPlant.fused_tick), every tick logged.

`plain_c` runs the same scenario in bench/plain_loop.c: MuJoCo's C API and the generated runtime linked
statically, no Python in the loop (mj_step only: no sensor model, no friction update).
"""

from __future__ import annotations

import json
import subprocess
import sysconfig
import time
from pathlib import Path

import numpy as np

F_DES = np.array([0.0, 0.0, -5.0])
S_Z = np.array([0.0, 0.0, 1.0])
SCENARIO = "tool down 5 mm above the object, pose hold on x, y, attitude; force control on z, F_des = -5 N"


def _scenario(robot, ctrl):
    """(plant at q0, q0, theta_ft, x_des, F_des, s, scenario) for the task geometry of the config: the press
    scenario, or, when the twin is already in contact at its start pose (a link capsule on the table), a
    hover 5 cm above the object under position control on every axis (said in the scenario text)."""
    from hicgen.ik import IKSolver
    from hicgen.sim.plant import PlantParams, TwinPlant
    from hicgen.tasks.geometry import scene_of_geometry

    cfg = robot.cfg
    geo = cfg.task.geometry
    plant = TwinPlant(cfg, PlantParams(scene=scene_of_geometry(geo)))
    ik = IKSolver(robot.model, cfg.frames.end_effector, robot.ws)
    top = geo.object_size[2] + geo.surface_layer
    scenario, F_des, s = SCENARIO, F_DES, S_Z
    for clearance in (0.005, 0.05):
        q0 = ik.solve((*geo.object_xy_ws, top + clearance), np.eye(3), robot.q_home, np.random.default_rng(0))
        plant.reset(q0)
        c = plant.truth().contact
        if max(c.hand_table, c.hand_object, c.links_table) == 0.0:
            break
        scenario = (f"hover 5 cm above the object, position control on every axis (at 5 mm above it the twin "
                    f"is in contact: links on the table {c.links_table:.0f} N, hand on the table {c.hand_table:.0f} N)")
        F_des, s = np.zeros(3), np.zeros(3)
    st = plant.static_truth()
    theta = np.r_[st["payload_mass"], st["payload_mass"] * st["payload_com"], st["sensor_bias"]]
    x_des = ctrl.law.forward_kinematics(q=q0)["x"]
    return plant, q0, theta, x_des, F_des, s, scenario


def run(robot, ctrl, sim_seconds: float = 3.0) -> dict:
    from hicgen.tasks.stepper import Stepper

    plant, q0, theta, x_des, F_des, s, scenario = _scenario(robot, ctrl)
    rt = ctrl.runtime({**ctrl.config_params(), "theta_ft": theta})
    step = Stepper(rt)
    ref = step.ref
    ref[:] = np.r_[x_des, np.zeros(12), F_des, s]
    steps = int(round(sim_seconds / plant.control_dt))
    t_read = t_ctrl = t_apply = t_phys = 0.0
    status_or = 0
    clock = time.perf_counter
    t0 = clock()
    for _ in range(steps):
        a = clock()
        m = plant.read()
        b = clock()
        tau, st = step.hic(m.q, m.w_meas, ref)
        c = clock()
        plant.apply(tau)
        d = clock()
        plant.step()
        e = clock()
        t_read += b - a
        t_ctrl += c - b
        t_apply += d - c
        t_phys += e - d
        status_or |= st
    wall = clock() - t0
    sim = steps * plant.control_dt
    diag = step.read()
    us = 1e6 / steps
    return dict(
        measured=True, simulated_s=sim, wall_s=wall, sim_s_per_wall_s=sim / wall, control_rate_hz=1.0 / plant.control_dt,
        per_step_us=dict(total=wall * us, plant_read=t_read * us, controller_fast_step=t_ctrl * us, plant_apply=t_apply * us,
                         plant_step=t_phys * us, loop_other=(wall - t_read - t_ctrl - t_apply - t_phys) * us),
        scenario=scenario, final_ws_F=list(map(float, diag.ws_F)), final_x_error=list(map(float, diag.x - x_des)),
        status_or=status_or, status_bits=ctrl.decode_status(status_or), n_contacts_final=int(plant.data.ncon),
        notes="hicgen.sim.plant.TwinPlant (sensor noise and bias, friction update) + Stepper (Runtime.fast()), no log",
        fused=fused(robot, ctrl, sim_seconds))


def fused(robot, ctrl, sim_seconds: float = 3.0) -> dict:
    """The same scenario as the demo's runner ticks it (hicgen.tasks.runner): plant.read in Python, then
    TwinPlant.fused_tick (the controller step, the clamp, the log row with the truth, the physics steps in one
    C call of hicgen/sim/cplant.c), every tick logged."""
    from hicgen.tasks.runlog import RunLog
    from hicgen.tasks.stepper import Stepper

    plant, q0, theta, x_des, F_des, s, scenario = _scenario(robot, ctrl)
    if not getattr(plant, "c_truth", False):
        return dict(measured=False, reason="the twin runs its Python path here (HICGEN_PLANT=python, or a tilted table)")
    step = Stepper(ctrl.runtime({**ctrl.config_params(), "theta_ft": theta}))
    step.ref[:] = np.r_[x_des, np.zeros(12), F_des, s]
    steps = int(round(sim_seconds / plant.control_dt))
    log = RunLog(len(q0), tuple(plant.bodies), capacity=steps + 1)
    tick, fq, fw = plant.fused_tick(step, log), step.fast.q, step.fast.w
    t_read = 0.0
    clock = time.perf_counter
    t0 = clock()
    for _ in range(steps):
        a = clock()
        m = plant.read()
        t_read += clock() - a
        fq[:], fw[:] = m.q, m.w_meas
        tick(True, 0)
    wall = clock() - t0
    us = 1e6 / steps
    return dict(measured=True, simulated_s=steps * plant.control_dt, wall_s=wall,
                sim_s_per_wall_s=steps * plant.control_dt / wall,
                per_step_us=dict(total=wall * us, plant_read=t_read * us, fused_tick=(wall - t_read) * us),
                logged_rows=int(log.k), final_F_hand_object=float(log.arrays().F_hand_object[-1]),
                notes="plant.read + TwinPlant.fused_tick (hicgen/sim/cplant.c), every tick logged: the demo's tick")


def plain_c(robot, ctrl, gen_dir, lib_dir, work_dir, sim_seconds: float = 10.0) -> dict:
    """The same scenario in bench/plain_loop.c (MuJoCo C API + the generated runtime, static): steps per second."""
    plant, q0, theta, x_des, F_des, s, scenario = _scenario(robot, ctrl)
    work = Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    scene, setup, exe, out = work / "loop_scene.xml", work / "loop_setup.txt", work / "plain_loop", work / "plain_loop.json"
    from hicgen.sim import twin

    scene.write_text(twin.build_spec(robot.cfg, plant.p.scene, robot.cfg.gravity_compensated_by_robot).to_xml())
    bias = np.asarray(plant.p.sensor.bias, float)
    nums = [len(plant.qadr), *map(int, plant.qadr), plant.f_adr.start, plant.t_adr.start, *map(repr, map(float, q0)),
            *map(repr, map(float, theta)), *map(repr, map(float, x_des)), *map(repr, map(float, F_des)),
            *map(repr, map(float, s)), *map(repr, map(float, bias))]
    setup.write_text(" ".join(map(str, nums)) + "\n")
    mj = Path(sysconfig.get_paths()["purelib"]) / "mujoco"
    P = ctrl.manifest["prefix"]
    src = Path(__file__).with_name("plain_loop.c")
    subprocess.run(["gcc", "-std=gnu11", "-O2", "-Wall", "-Wextra", f"-DHICGEN_P={P}", f'-DHICGEN_HEADER="{P}.h"',
                    f"-I{gen_dir}", f"-I{mj / 'include'}", "-o", str(exe), str(src), str(Path(lib_dir) / f"libhicgen_{P}.a"),
                    str(next(mj.glob("libmujoco.so*"))), f"-Wl,-rpath,{mj}", "-lm"], check=True)
    subprocess.run([str(exe), str(scene), str(setup), str(sim_seconds), str(out)], check=True)
    res = json.loads(out.read_text())
    res.update(measured=True, scenario=scenario + " (sensor bias, no noise; mj_step only)",
               status_bits=ctrl.decode_status(res["status_or"]),
               note="generated library (static, the build of lib_dir), plain_loop.c -O2, MuJoCo from the wheel")
    return res
