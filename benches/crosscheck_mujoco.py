"""Replays phpush result lines in MuJoCo, an engine that is not rapier.

Reads result lines (JSONL) and writes, for each, what every push did in
MuJoCo: the cylinders' end positions and the 3D flags (stalled, toppled,
fell). `benches/crosscheck.sh` runs it and hands its output to
`cargo bench --bench crosscheck`, which judges those end states by phpush's
own rules, so the goal test is written once, in Rust.

The world is the 3D evaluator's (docs/physics.md, "Judging"): upright
cylinders of the scene's radius, height and mass on a floor box that ends at
the open edge, box walls, the arm a horizontal capsule at the push height
following the tip waypoints at the arm's speed, and the same force limit (the
arm's contact force averaged over `--force-window`, back off 1 cm, retract).
MuJoCo's own contact model does the rest: soft constraints, an elliptic
friction cone, several contact points per convex pair (multiccd).

    python crosscheck_mujoco.py results.jsonl --out mujoco.jsonl [--jobs N]
"""

import argparse
import json
import math
import os
import sys
from multiprocessing import Pool

import mujoco
import numpy as np

# phpush::sim::PhysicsParams' defaults, docs/physics.md.
DISC_MASS = 0.25
FLOOR_FRICTION = 0.4
CONTACT_FRICTION = 0.3
GRAVITY = 9.81
SETTLE_TIME = 0.5
REST_SPEED = 1e-3
BACK_OFF = 0.01
TOPPLE_COS = math.cos(math.pi / 6)
SLAB = 0.05
# phpush::scene::Arm's defaults.
ARM = {"radius": 0.04, "speed": 0.1, "max_force": 20.0, "push_height": None}


def load_scene(path):
    with open(path) as f:
        s = json.load(f)
    arm = dict(ARM)
    arm.update(s.get("arm", {}))
    if arm["push_height"] is None:
        arm["push_height"] = s["object_height"] / 2
    s["arm"] = arm
    return s


def arm_length(s):
    return 2.0 * (s["shelf"]["depth"] + s["shelf"]["width"]) + 1.0


def outside_x(s):
    return -(s["arm"]["radius"] + 0.01)


# MuJoCo's solver settings, from the command line (see main).
SOLVER = {"impratio": 1.0, "noslip": 0}


def model_xml(s, config, heading, dt):
    d, w = s["shelf"]["depth"], s["shelf"]["width"]
    r, h = s["object_radius"], s["object_height"]
    hw = max(3.0 * h, 0.3) / 2
    tail = [-heading[0] * arm_length(s), -heading[1] * arm_length(s)]
    # Walls and floor collide with cylinders only (bit 1); the arm with
    # cylinders only (bit 2): phpush judges the arm's wall contact
    # geometrically.
    static = 'contype="1" conaffinity="1" condim="3"'
    bodies = []
    for i, (x, y) in enumerate([config["target"]] + config["obstacles"]):
        bodies.append(
            f'<body name="c{i}" pos="{x} {y} {h / 2}"><freejoint/>'
            f'<geom type="cylinder" size="{r} {h / 2}" mass="{DISC_MASS}" '
            f'friction="{CONTACT_FRICTION} 0.005 0.0001" contype="1" conaffinity="3" condim="3"/>'
            "</body>"
        )
    return f"""
<mujoco>
  <option timestep="{dt}" gravity="0 0 {-GRAVITY}" cone="elliptic" integrator="implicitfast"
          impratio="{SOLVER['impratio']}" noslip_iterations="{SOLVER['noslip']}">
    <flag multiccd="enable"/>
  </option>
  <worldbody>
    <geom name="floor" type="box" pos="{d / 2} {w / 2} {-SLAB}" size="{d / 2} {w / 2 + SLAB} {SLAB}"
          friction="{FLOOR_FRICTION} 0.005 0.0001" {static}/>
    <geom type="box" pos="{d / 2 + SLAB} {-SLAB} {hw}" size="{d / 2 + SLAB} {SLAB} {hw}"
          friction="{CONTACT_FRICTION} 0.005 0.0001" {static}/>
    <geom type="box" pos="{d / 2 + SLAB} {w + SLAB} {hw}" size="{d / 2 + SLAB} {SLAB} {hw}"
          friction="{CONTACT_FRICTION} 0.005 0.0001" {static}/>
    <geom type="box" pos="{d + SLAB} {w / 2} {hw}" size="{SLAB} {w / 2 + 2 * SLAB} {hw}"
          friction="{CONTACT_FRICTION} 0.005 0.0001" {static}/>
    <body name="arm" pos="0 0 {s['arm']['push_height']}">
      <joint name="ax" type="slide" axis="1 0 0" damping="0"/>
      <joint name="ay" type="slide" axis="0 1 0" damping="0"/>
      <geom name="arm" type="capsule" fromto="{tail[0]} {tail[1]} 0 0 0 0" size="{s['arm']['radius']}"
            mass="1000" friction="{CONTACT_FRICTION} 0.005 0.0001" contype="2" conaffinity="2" condim="3"/>
    </body>
    {"".join(bodies)}
  </worldbody>
</mujoco>"""


def sample(path, step, out_x):
    """phpush::sim::PathSampler: steps of at most `step`, jumping over
    segments wholly outside the shelf."""
    pts = []
    for a, b in zip(path, path[1:]):
        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.linalg.norm(b - a))
        if a[0] <= out_x + 1e-9 and b[0] <= out_x + 1e-9:
            pts.append(b)
            continue
        t = step
        while t < length:
            pts.append(a + (b - a) * (t / length))
            t += step
        if length > 0:
            pts.append(b)
    return pts


class World:
    def __init__(self, s, config, heading, dt, window):
        self.s = s
        self.dt = dt
        self.heading = np.asarray(heading, float)
        self.model = mujoco.MjModel.from_xml_string(model_xml(s, config, heading, dt))
        self.data = mujoco.MjData(self.model)
        self.arm_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "arm")
        self.n = 1 + len(config["obstacles"])
        self.window = max(1, math.ceil(window / dt - 1e-9))
        self.impulses = []
        self.force = np.zeros(6)
        mujoco.mj_forward(self.model, self.data)

    def place(self, tip):
        self.data.qpos[0:2] = tip
        self.data.qvel[0:2] = 0
        mujoco.mj_forward(self.model, self.data)

    def tip(self):
        return np.array(self.data.qpos[0:2])

    def step(self, tip):
        """Moves the tip to `tip` over one step; the arm's contact force
        averaged over the window (N)."""
        here = self.tip()
        self.data.qvel[0:2] = (np.asarray(tip) - here) / self.dt
        mujoco.mj_step(self.model, self.data)
        self.data.qpos[0:2] = tip
        total = np.zeros(3)
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if c.geom1 != self.arm_geom and c.geom2 != self.arm_geom:
                continue
            mujoco.mj_contactForce(self.model, self.data, i, self.force)
            normal = np.asarray(c.frame[0:3])
            total += self.force[0] * normal
        self.impulses.append(float(np.linalg.norm(total)) * self.dt)
        if len(self.impulses) > self.window:
            self.impulses.pop(0)
        return sum(self.impulses) / (self.window * self.dt)

    def back_off_and_retract(self, tip, moved, step):
        m = np.linalg.norm(moved)
        back = tip - (moved / m if m > 0 else self.heading) * BACK_OFF
        out_x = outside_x(self.s)
        along = max((back[0] - out_x) / self.heading[0], 0.0) if self.heading[0] > 1e-9 else 0.0
        for p in sample([tip, back, back - self.heading * along], step, out_x):
            self.step(p)

    def at_rest(self):
        v = self.data.qvel[2:].reshape(self.n, 6)
        return bool(np.all(np.linalg.norm(v[:, :3], axis=1) < REST_SPEED)
                    and np.all(np.linalg.norm(v[:, 3:], axis=1) < REST_SPEED))

    def bodies(self):
        q = self.data.qpos[2:].reshape(self.n, 7)
        return q

    def config(self):
        q = self.bodies()
        return {"target": q[0, 0:2].tolist(), "obstacles": q[1:, 0:2].tolist()}

    def fell(self):
        return bool(np.any(self.bodies()[:, 2] < 0.0))

    def toppled(self):
        for quat in self.bodies()[:, 3:7]:
            mat = np.zeros(9)
            mujoco.mju_quat2Mat(mat, quat)
            if mat[8] < TOPPLE_COS:
                return True
        return False


def rollout(s, config, action, dt, window):
    """One push from `config`, as phpush's Rapier3dSim::rollout does it."""
    heading = action["heading"]
    world = World(s, config, heading, dt, window)
    speed = s["arm"]["speed"]
    step = speed * dt
    path = action["waypoints"]
    tip = np.asarray(path[0], float)
    world.place(tip)
    stalled = False
    for nxt in sample(path, step, outside_x(s)):
        force = world.step(nxt)
        moved = nxt - tip
        tip = nxt
        if force > s["arm"]["max_force"]:
            stalled = True
            world.back_off_and_retract(tip, moved, step)
            break
    rest = world.tip()
    for _ in range(math.ceil(SETTLE_TIME / dt)):
        if world.at_rest():
            break
        world.step(rest)
    cfg = world.config()
    finite = all(math.isfinite(v) for p in [cfg["target"]] + cfg["obstacles"] for v in p)
    return {
        "end": cfg,
        "stalled": stalled,
        "toppled": finite and world.toppled(),
        "fell": finite and world.fell(),
    }


def jittered(config, sigma, seed):
    """The start poses moved by a normal draw of σ each, a probe of how much
    a plan's outcome hangs on tenths of a millimetre."""
    if sigma <= 0:
        return config
    rng = np.random.default_rng(seed)
    move = lambda p: (np.asarray(p, float) + rng.normal(0.0, sigma, 2)).tolist()
    return {"target": move(config["target"]), "obstacles": [move(p) for p in config["obstacles"]]}


def replay(args):
    line, root, dt, window, jitter = args
    r = json.loads(line)
    s = load_scene(os.path.join(root, r["scene"]))
    seed = sum(ord(c) for c in r["scene"] + r["planner"])
    config = jittered({"target": s["target"], "obstacles": s["obstacles"]}, jitter, seed)
    pushes = []
    for a in r["actions"]:
        out = rollout(s, config, a, dt, window)
        pushes.append(out)
        config = out["end"]
    return json.dumps({"scene": r["scene"], "planner": r["planner"], "pushes": pushes})


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="result lines (JSONL) to replay")
    p.add_argument("--out", required=True, help="where to write MuJoCo's pushes (JSONL)")
    p.add_argument("--root", default=".", help="folder the result lines' scene paths are relative to")
    p.add_argument("--dt", type=float, default=0.002, help="MuJoCo's time step (s)")
    p.add_argument("--force-window", type=float, default=0.04,
                   help="the arm's contact force is averaged over this long (s)")
    p.add_argument("--impratio", type=float, default=1.0,
                   help="MuJoCo's frictional-to-normal impedance ratio (higher: less creep in static friction)")
    p.add_argument("--noslip", type=int, default=0,
                   help="MuJoCo's noslip iterations (0: off; more: friction that does not creep)")
    p.add_argument("--jitter", type=float, default=0.0,
                   help="move every start pose by a normal draw of this σ (m) first: how chaotic a plan is")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = p.parse_args()
    SOLVER.update(impratio=a.impratio, noslip=a.noslip)
    with open(a.results) as f:
        lines = [l for l in f if l.strip()]
    work = [(l, a.root, a.dt, a.force_window, a.jitter) for l in lines]
    with Pool(a.jobs) as pool, open(a.out, "w") as out:
        for i, row in enumerate(pool.imap(replay, work, chunksize=1)):
            out.write(row + "\n")
            if (i + 1) % 50 == 0 or i + 1 == len(work):
                print(f"crosscheck: {i + 1} of {len(work)} plans replayed in MuJoCo", file=sys.stderr)


if __name__ == "__main__":
    main()
