"""What the cross-check's engines share: phpush's scenes, the arm's path and
force limit, the settling and the flags, and the command line.

An engine module subclasses `Engine` (build the world, advance it one step
with the arm at a new tip, read the bodies) and calls `main(Engine, name)`.
Each replays result lines (JSONL) and writes, for each, what every push did
there: the cylinders' end positions and the 3D flags (stalled, toppled,
fell). `benches/crosscheck.sh` hands that to `cargo bench --bench
crosscheck`, which judges those end states by phpush's own rules, so the
goal test is written once, in Rust.

The world is the 3D evaluator's (docs/physics.md, "Judging"): upright
cylinders of the scene's radius, height and mass on a floor box that ends at
the open edge, box walls, the arm a horizontal capsule at the push height
following the tip waypoints at the arm's speed, and the same force limit
(the arm's contact force averaged over `--force-window`, back off 1 cm,
retract).
"""

import argparse
import json
import math
import os
import sys
from multiprocessing import Pool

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


def walls(s):
    """The floor and the three walls as boxes: (centre, half extents, is the floor)."""
    d, w = s["shelf"]["depth"], s["shelf"]["width"]
    hw = max(3.0 * s["object_height"], 0.3) / 2
    return [
        ((d / 2, w / 2, -SLAB), (d / 2, w / 2 + SLAB, SLAB), True),
        ((d / 2 + SLAB, -SLAB, hw), (d / 2 + SLAB, SLAB, hw), False),
        ((d / 2 + SLAB, w + SLAB, hw), (d / 2 + SLAB, SLAB, hw), False),
        ((d + SLAB, w / 2, hw), (SLAB, w / 2 + 2 * SLAB, hw), False),
    ]


def cylinders(config):
    return [config["target"]] + config["obstacles"]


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


class Engine:
    """One push's world in some engine. Subclasses build it in `__init__`
    (after calling this one) and give `advance`, `tip`, `place`, `poses`,
    `speeds` and `up`."""

    # Engine settings from the command line: {name: (type, default, help)}.
    OPTIONS = {}
    settings = {}

    def __init__(self, s, config, heading, dt, window):
        self.s = s
        self.dt = dt
        self.heading = np.asarray(heading, float)
        self.n = len(cylinders(config))
        self.window = max(1, math.ceil(window / dt - 1e-9))
        self.impulses = []

    def step(self, tip):
        """Moves the tip to `tip` over one step; the arm's contact force
        averaged over the window (N)."""
        self.impulses.append(self.advance(np.asarray(tip, float)) * self.dt)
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
        lin, ang = self.speeds()
        return bool(np.all(lin < REST_SPEED) and np.all(ang < REST_SPEED))

    def config(self):
        q = self.poses()
        return {"target": q[0, 0:2].tolist(), "obstacles": q[1:, 0:2].tolist()}

    def fell(self):
        return bool(np.any(self.poses()[:, 2] < 0.0))

    def toppled(self):
        return bool(np.any(self.up() < TOPPLE_COS))


def rollout(engine, s, config, action, dt, window):
    """One push from `config`, as phpush's Rapier3dSim::rollout does it."""
    world = engine(s, config, action["heading"], dt, window)
    step = s["arm"]["speed"] * dt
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
    finite = all(math.isfinite(v) for p in cylinders(cfg) for v in p)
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


ENGINE = None


def replay(args):
    line, root, dt, window, jitter, settings = args
    ENGINE.settings = settings
    r = json.loads(line)
    s = load_scene(os.path.join(root, r["scene"]))
    seed = sum(ord(c) for c in r["scene"] + r["planner"])
    config = jittered({"target": s["target"], "obstacles": s["obstacles"]}, jitter, seed)
    pushes = []
    for a in r["actions"]:
        out = rollout(ENGINE, s, config, a, dt, window)
        pushes.append(out)
        config = out["end"]
    return json.dumps({"scene": r["scene"], "planner": r["planner"], "pushes": pushes})


def main(engine, name, doc):
    """The command line: replays a results file's plans in `engine`."""
    global ENGINE
    ENGINE = engine
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("results", help="result lines (JSONL) to replay")
    p.add_argument("--out", required=True, help=f"where to write {name}'s pushes (JSONL)")
    p.add_argument("--root", default=".", help="folder the result lines' scene paths are relative to")
    p.add_argument("--dt", type=float, default=0.002, help=f"{name}'s time step (s)")
    p.add_argument("--force-window", type=float, default=0.04,
                   help="the arm's contact force is averaged over this long (s)")
    p.add_argument("--jitter", type=float, default=0.0,
                   help="move every start pose by a normal draw of this σ (m) first: how chaotic a plan is")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    for key, (kind, default, text) in engine.OPTIONS.items():
        p.add_argument("--" + key.replace("_", "-"), type=kind, default=default, help=text)
    a = p.parse_args()
    settings = {key: getattr(a, key) for key in engine.OPTIONS}
    with open(a.results) as f:
        lines = [l for l in f if l.strip()]
    work = [(l, a.root, a.dt, a.force_window, a.jitter, settings) for l in lines]
    with Pool(a.jobs) as pool, open(a.out, "w") as out:
        for i, row in enumerate(pool.imap(replay, work, chunksize=1)):
            out.write(row + "\n")
            if (i + 1) % 50 == 0 or i + 1 == len(work):
                print(f"crosscheck: {i + 1} of {len(work)} plans replayed in {name}", file=sys.stderr)
