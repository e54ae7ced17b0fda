"""Writes the MJCF model that examples/embed/mujoco_panda.cpp runs: example-robot-data's Panda
URDF as imp's MuJoCo peer prepares it (tests/peers/mujoco_urdf.py), with the table of
tasks/panda_wipe.imp's scene and a tool sphere at the hand's TCP (its bottom 1 cm below the
TCP, where the fingertips reach).

  panda_mjcf.py PANDA.urdf OUT.xml
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../tests/peers"))
import mujoco  # noqa: E402
from mujoco_urdf import load_spec  # noqa: E402

TOOL_RADIUS = 0.01
# panda_link7 to panda_hand_tcp (link8 0.107 m, the hand's TCP 0.1034 m); MuJoCo fuses the
# fixed links into panda_link7.
TCP_OFFSET = [0, 0, 0.2104]
# The script's `table top { at [0.45, 0, 0.075] m  size [0.5, 0.8, 0.05] m }`.
TABLE_CENTRE = [0.45, 0, 0.075]
TABLE_HALF = [0.25, 0.4, 0.025]


def main():
    urdf, out = sys.argv[1], sys.argv[2]
    spec = load_spec(urdf)
    spec.body("panda_link7").add_geom(
        name="tool", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[TOOL_RADIUS, 0, 0], pos=TCP_OFFSET)
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=TABLE_HALF,
                            pos=TABLE_CENTRE)
    spec.option.timestep = 1e-3
    spec.compile()
    with open(out, "w") as f:
        f.write(spec.to_xml())


if __name__ == "__main__":
    main()
