"""Replays phpush result lines in PyBullet (Bullet), a second engine that is
not rapier.

The world and the rules are crosscheck_replay's; Bullet's own contact model
does the rest: a persistent contact manifold of up to four points per pair,
a sequential-impulse solver, a friction cone. Bullet multiplies two bodies'
frictions, so each body gets the factor that makes every pair's product the
project's coefficient (cylinder–floor 0.4, every other pair 0.3). The arm is
a heavy body whose velocity is set each step and whose pose is then put
exactly on the path, as MuJoCo's slide joints are.

    python crosscheck_pybullet.py results.jsonl --out pybullet.jsonl [--jobs N]
"""

import math

import numpy as np
import pybullet as pb

from crosscheck_replay import (CONTACT_FRICTION, DISC_MASS, FLOOR_FRICTION, GRAVITY, Engine,
                               arm_length, cylinders, main, walls)

ARM_MASS = 1000.0
CYLINDER_MU = math.sqrt(CONTACT_FRICTION)
# Collision groups: statics 1, cylinders 2, the arm 4; the arm meets
# cylinders only, as in the 3D evaluator.
STATIC, CYLINDER, ARM_GROUP = 1, 2, 4
CLIENT = None


def client():
    """One Bullet world a process, reset for every push."""
    global CLIENT
    if CLIENT is None:
        CLIENT = pb.connect(pb.DIRECT)
    return CLIENT


class PyBullet(Engine):
    OPTIONS = {
        "iterations": (int, 200, "Bullet's solver iterations a step (200: where its dense verdicts stop moving)"),
        "margin": (float, 0.001, "Bullet's collision margin on every shape (m)"),
    }

    def __init__(self, s, config, heading, dt, window):
        super().__init__(s, config, heading, dt, window)
        c = self.c = client()
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0,
                                     numSolverIterations=self.settings["iterations"],
                                     deterministicOverlappingPairs=1, physicsClientId=c)
        margin = self.settings["margin"]
        for centre, half, floor in walls(s):
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
            body = pb.createMultiBody(0, shape, basePosition=centre, physicsClientId=c)
            mu = (FLOOR_FRICTION if floor else CONTACT_FRICTION) / CYLINDER_MU
            self.dress(body, mu, margin, STATIC, CYLINDER)
        r, h = s["object_radius"], s["object_height"]
        self.bodies = []
        for x, y in cylinders(config):
            shape = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
            body = pb.createMultiBody(DISC_MASS, shape, basePosition=[x, y, h / 2],
                                      useMaximalCoordinates=True, physicsClientId=c)
            self.dress(body, CYLINDER_MU, margin, CYLINDER, STATIC | CYLINDER | ARM_GROUP)
            self.bodies.append(body)
        length = arm_length(s)
        yaw = math.atan2(heading[1], heading[0])
        # Bullet's capsule runs along z; turned onto the heading, its tip
        # at the body's origin (the shape's centre half a length behind).
        turn = pb.getQuaternionFromEuler([0, math.pi / 2, yaw])
        shape = pb.createCollisionShape(pb.GEOM_CAPSULE, radius=s["arm"]["radius"], height=length,
                                        collisionFramePosition=[0, 0, -length / 2],
                                        physicsClientId=c)
        self.height = s["arm"]["push_height"]
        self.turn = turn
        self.arm = pb.createMultiBody(ARM_MASS, shape, basePosition=[0, 0, self.height],
                                      baseOrientation=turn, useMaximalCoordinates=True,
                                      physicsClientId=c)
        self.dress(self.arm, CYLINDER_MU, margin, ARM_GROUP, CYLINDER)
        self.here = np.zeros(2)

    def dress(self, body, mu, margin, group, mask):
        pb.changeDynamics(body, -1, lateralFriction=mu, spinningFriction=0, rollingFriction=0,
                          restitution=0, linearDamping=0, angularDamping=0, collisionMargin=margin,
                          physicsClientId=self.c)
        pb.setCollisionFilterGroupMask(body, -1, group, mask, physicsClientId=self.c)

    def place(self, tip):
        self.here = np.asarray(tip, float)
        pb.resetBasePositionAndOrientation(self.arm, [tip[0], tip[1], self.height], self.turn,
                                           physicsClientId=self.c)
        pb.resetBaseVelocity(self.arm, [0, 0, 0], [0, 0, 0], physicsClientId=self.c)

    def tip(self):
        return self.here.copy()

    def advance(self, tip):
        v = (tip - self.here) / self.dt
        pb.resetBaseVelocity(self.arm, [v[0], v[1], 0], [0, 0, 0], physicsClientId=self.c)
        pb.applyExternalForce(self.arm, -1, [0, 0, ARM_MASS * GRAVITY], [tip[0], tip[1], self.height],
                              pb.WORLD_FRAME, physicsClientId=self.c)
        pb.stepSimulation(physicsClientId=self.c)
        total = np.zeros(3)
        for point in pb.getContactPoints(bodyA=self.arm, physicsClientId=self.c):
            total += point[9] * np.asarray(point[7])
        self.place(tip)
        return float(np.linalg.norm(total))

    def poses(self):
        rows = []
        for b in self.bodies:
            pos, quat = pb.getBasePositionAndOrientation(b, physicsClientId=self.c)
            rows.append(list(pos) + list(quat))
        return np.array(rows)

    def speeds(self):
        lin, ang = [], []
        for b in self.bodies:
            v, w = pb.getBaseVelocity(b, physicsClientId=self.c)
            lin.append(np.linalg.norm(v))
            ang.append(np.linalg.norm(w))
        return np.array(lin), np.array(ang)

    def up(self):
        ups = []
        for q in self.poses()[:, 3:7]:
            ups.append(pb.getMatrixFromQuaternion(q, physicsClientId=self.c)[8])
        return np.array(ups)


if __name__ == "__main__":
    main(PyBullet, "PyBullet", __doc__)
