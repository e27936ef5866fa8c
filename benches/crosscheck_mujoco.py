"""Replays phpush result lines in MuJoCo, an engine that is not rapier.

The world and the rules are crosscheck_replay's; MuJoCo's own contact model
does the rest: soft constraints, an elliptic friction cone, several contact
points per convex pair (multiccd).

    python crosscheck_mujoco.py results.jsonl --out mujoco.jsonl [--jobs N]
"""

import mujoco
import numpy as np

from crosscheck_replay import (CONTACT_FRICTION, DISC_MASS, FLOOR_FRICTION, GRAVITY, Engine,
                               arm_length, cylinders, main, walls)


def model_xml(s, config, heading, dt, settings):
    r, h = s["object_radius"], s["object_height"]
    tail = [-heading[0] * arm_length(s), -heading[1] * arm_length(s)]
    # Walls and floor collide with cylinders only (bit 1); the arm with
    # cylinders only (bit 2): phpush judges the arm's wall contact
    # geometrically.
    static = 'contype="1" conaffinity="1" condim="3"'
    boxes = [
        f'<geom type="box" pos="{c[0]} {c[1]} {c[2]}" size="{e[0]} {e[1]} {e[2]}" '
        f'friction="{FLOOR_FRICTION if floor else CONTACT_FRICTION} 0.005 0.0001" {static}/>'
        for c, e, floor in walls(s)
    ]
    bodies = [
        f'<body name="c{i}" pos="{x} {y} {h / 2}"><freejoint/>'
        f'<geom type="cylinder" size="{r} {h / 2}" mass="{DISC_MASS}" '
        f'friction="{CONTACT_FRICTION} 0.005 0.0001" contype="1" conaffinity="3" condim="3"/>'
        "</body>"
        for i, (x, y) in enumerate(cylinders(config))
    ]
    return f"""
<mujoco>
  <option timestep="{dt}" gravity="0 0 {-GRAVITY}" cone="elliptic" integrator="implicitfast"
          impratio="{settings['impratio']}" noslip_iterations="{settings['noslip']}">
    <flag multiccd="enable"/>
  </option>
  <worldbody>
    {"".join(boxes)}
    <body name="arm" pos="0 0 {s['arm']['push_height']}">
      <joint name="ax" type="slide" axis="1 0 0" damping="0"/>
      <joint name="ay" type="slide" axis="0 1 0" damping="0"/>
      <geom name="arm" type="capsule" fromto="{tail[0]} {tail[1]} 0 0 0 0" size="{s['arm']['radius']}"
            mass="1000" friction="{CONTACT_FRICTION} 0.005 0.0001" contype="2" conaffinity="2" condim="3"/>
    </body>
    {"".join(bodies)}
  </worldbody>
</mujoco>"""


class MuJoCo(Engine):
    OPTIONS = {
        "impratio": (float, 1.0, "MuJoCo's frictional-to-normal impedance ratio (higher: less creep in static friction)"),
        "noslip": (int, 0, "MuJoCo's noslip iterations (0: off; more: friction that does not creep)"),
    }

    def __init__(self, s, config, heading, dt, window):
        super().__init__(s, config, heading, dt, window)
        self.model = mujoco.MjModel.from_xml_string(model_xml(s, config, heading, dt, self.settings))
        self.data = mujoco.MjData(self.model)
        self.arm_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "arm")
        self.force = np.zeros(6)
        mujoco.mj_forward(self.model, self.data)

    def place(self, tip):
        self.data.qpos[0:2] = tip
        self.data.qvel[0:2] = 0
        mujoco.mj_forward(self.model, self.data)

    def tip(self):
        return np.array(self.data.qpos[0:2])

    def advance(self, tip):
        self.data.qvel[0:2] = (tip - self.tip()) / self.dt
        mujoco.mj_step(self.model, self.data)
        self.data.qpos[0:2] = tip
        total = np.zeros(3)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if c.geom1 != self.arm_geom and c.geom2 != self.arm_geom:
                continue
            mujoco.mj_contactForce(self.model, self.data, i, self.force)
            total += self.force[0] * np.asarray(c.frame[0:3])
        return float(np.linalg.norm(total))

    def poses(self):
        return self.data.qpos[2:].reshape(self.n, 7)

    def speeds(self):
        v = self.data.qvel[2:].reshape(self.n, 6)
        return np.linalg.norm(v[:, :3], axis=1), np.linalg.norm(v[:, 3:], axis=1)

    def up(self):
        mat = np.zeros(9)
        ups = []
        for quat in self.poses()[:, 3:7]:
            mujoco.mju_quat2Mat(mat, quat)
            ups.append(mat[8])
        return np.array(ups)


if __name__ == "__main__":
    main(MuJoCo, "MuJoCo", __doc__)
