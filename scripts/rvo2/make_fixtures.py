"""Writes crowd-sim/tests/fixtures/rvo2/{circle,blocks}.csv: RVO2 2.0.3's own trajectories (via
pyrvo 0.4.3, which bundles the C++ library) for its Circle and Blocks examples, the first 100
steps
and every 10th step to 1000, for crowd-sim's ORCA to be compared with.

Preferred velocities are computed here in float32 exactly as RVO2's examples compute them in
C++ float (goal - position, normalised when longer than 1), so both sides feed ORCA identical
inputs. RVO2's Blocks example also adds a tiny rand() perturbation to break symmetry; it is left
out here (on both sides) so the reference is deterministic.

Columns: step,agent,x,y (step 0 = initial positions), float32 values printed exactly.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pyrvo

f32 = np.float32
STEPS = 1000
# Every step up to DENSE_UNTIL, then every SPARSE_EVERY-th: the crowds only meet in earnest
# after a few hundred steps (Circle's agents reach the centre around step 400).
DENSE_UNTIL = 100
SPARSE_EVERY = 10


def circle():
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(0.25)
    sim.set_agent_defaults(15.0, 10, 10.0, 10.0, 1.5, 2.0)
    goals = []
    for i in range(250):
        a = i * 2.0 * math.pi / 250.0
        p = (f32(200.0) * f32(math.cos(a)), f32(200.0) * f32(math.sin(a)))
        sim.add_agent((float(p[0]), float(p[1])))
        goals.append((-p[0], -p[1]))
    return sim, goals


def blocks():
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(0.25)
    sim.set_agent_defaults(15.0, 10, 5.0, 5.0, 2.0, 2.0)
    goals = []
    for i in range(5):
        for j in range(5):
            for (x, y), g in (
                ((55.0 + i * 10.0, 55.0 + j * 10.0), (-75.0, -75.0)),
                ((-55.0 - i * 10.0, 55.0 + j * 10.0), (75.0, -75.0)),
                ((55.0 + i * 10.0, -55.0 - j * 10.0), (-75.0, 75.0)),
                ((-55.0 - i * 10.0, -55.0 - j * 10.0), (75.0, 75.0)),
            ):
                sim.add_agent((x, y))
                goals.append((f32(g[0]), f32(g[1])))
    for poly in (
        [(-10.0, 40.0), (-40.0, 40.0), (-40.0, 10.0), (-10.0, 10.0)],
        [(10.0, 40.0), (10.0, 10.0), (40.0, 10.0), (40.0, 40.0)],
        [(10.0, -40.0), (40.0, -40.0), (40.0, -10.0), (10.0, -10.0)],
        [(-10.0, -40.0), (-10.0, -10.0), (-40.0, -10.0), (-40.0, -40.0)],
    ):
        sim.add_obstacle([(x, y) for x, y in poly])
    sim.process_obstacles()
    return sim, goals


def run(sim, goals, out):
    n = sim.get_num_agents()
    with open(out, "w") as fh:
        fh.write("step,agent,x,y\n")
        for step in range(STEPS + 1):
            for i in range(n if step <= DENSE_UNTIL or step % SPARSE_EVERY == 0 else 0):
                p = sim.get_agent_position(i)
                fh.write(f"{step},{i},{f32(p.x)!r},{f32(p.y)!r}\n".replace("np.float32(", "").replace(")", ""))
            if step == STEPS:
                break
            for i in range(n):
                p = sim.get_agent_position(i)
                gx, gy = goals[i][0] - f32(p.x), goals[i][1] - f32(p.y)
                sq = gx * gx + gy * gy
                if sq > f32(1.0):
                    # RVO::normalize: v / abs(v), and RVO2 divides by multiplying with 1/s.
                    inv = f32(1.0) / np.sqrt(sq, dtype=np.float32)
                    gx, gy = gx * inv, gy * inv
                sim.set_agent_pref_velocity(i, (float(gx), float(gy)))
            sim.do_step()


def main():
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "crowd-sim/tests/fixtures/rvo2"
    out.mkdir(parents=True, exist_ok=True)
    for name, build in (("circle", circle), ("blocks", blocks)):
        sim, goals = build()
        run(sim, goals, out / f"{name}.csv")
        print(f"wrote {out / (name + '.csv')}")


if __name__ == "__main__":
    main()
