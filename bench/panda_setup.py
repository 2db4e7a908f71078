"""A second 7-DoF arm for the bench: the Franka Panda of `example-robot-data`, as a hicgen serial chain.

    .venv/bin/python bench/panda_setup.py [--out build/panda]

Writes OUT/panda.urdf and OUT/robot.toml. The URDF is the package's panda.urdf with the two finger
joints made fixed at q = 0 (the law needs a serial chain; a gripper-locking URDF import is issue 9's,
not this script's), every <visual> and <collision> dropped (no meshes to resolve), and one massless
link `contact_point` on panda_hand_tcp rotated by pi about y, so that E has the LWR4+'s convention
(z_E up when the tool points down: tool-down is Phi = 0, far from the ZYX singularity). Frames: base
panda_link0, sensor S = panda_link8 (the flange, where a wrist F/T sensor sits: the hand and fingers
are the payload), E = contact_point, null-space frames panda_link4 (elbow altitude) and panda_link5.
Limits from Franka's datasheet (87/12 Nm); FCI compensates gravity itself. [controller] as the LWR4+'s.
"""

from __future__ import annotations

import argparse
import re
import sysconfig
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_URDF = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
FRAMES = dict(base="panda_link0", sensor="panda_link8", end_effector="contact_point", null_space_position="panda_link4",
              null_space_attitude="panda_link5")
ROBOT = dict(name="panda", torque_limits=[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
             q_home=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def serial_urdf(src: Path) -> str:
    root = ET.parse(src).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for joint in root.iter("joint"):
        if joint.get("name") in FINGERS:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller"):
                for el in joint.findall(tag):
                    joint.remove(el)
    ET.SubElement(root, "link", name="contact_point")
    j = ET.SubElement(root, "joint", name="tcp_to_contact", type="fixed")
    ET.SubElement(j, "parent", link="panda_hand_tcp")
    ET.SubElement(j, "child", link="contact_point")
    ET.SubElement(j, "origin", xyz="0 0 0", rpy="0 3.141592653589793 0")
    return ET.tostring(root, encoding="unicode")


def robot_toml(lwr_toml: str) -> str:
    """The LWR4+'s robot.toml with the Panda's [robot] and [frames]; [frames.ws] and [controller] kept."""
    out = lwr_toml
    out = re.sub(r'name = "lwr4plus"', 'name = "panda"', out)
    out = re.sub(r'urdf = "lwr4plus.urdf"', 'urdf = "panda.urdf"', out)
    out = re.sub(r"torque_limits = \[[^\]]*\]", f"torque_limits = {ROBOT['torque_limits']}", out)
    out = re.sub(r"q_home = \[[^\]]*\]", f"q_home = {ROBOT['q_home']}", out)
    for key, value in FRAMES.items():
        out = re.sub(rf'^{key} = "[^"]*"', f'{key} = "{value}"', out, flags=re.M)
    out = re.sub(r"approach_K_p = \[[^\]]*\]", f"approach_K_p = {[700.0] * 7}", out)
    out = re.sub(r"approach_K_d = \[[^\]]*\]", f"approach_K_d = {[30.0] * 7}", out)
    return "# Franka Panda for the bench (bench/panda_setup.py), from the LWR4+'s config.\n" + out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/panda")
    args = ap.parse_args(argv)
    if not PACKAGE_URDF.is_file():
        raise SystemExit(f"{PACKAGE_URDF}: not found (.venv/bin/pip install example-robot-data)")
    out = ROOT / args.out
    out.mkdir(parents=True, exist_ok=True)
    (out / "panda.urdf").write_text(serial_urdf(PACKAGE_URDF))
    (out / "robot.toml").write_text(robot_toml((ROOT / "hicgen/robots/lwr4plus/robot.toml").read_text()))
    print(f"wrote {out / 'panda.urdf'} and {out / 'robot.toml'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
