"""Times RVO2 2.0.3's own step (pyrvo's do_step) on its Circle scenario, as `crowd-sim bench`
does for crowd-sim: same agents, radius scaling, parameters and preferred velocities.
Prints JSON with `ms_per_step` (mean over the timed steps, after one warm-up step).

    scripts/rvo2-python.sh scripts/rvo2/bench_rvo2.py --agents 1000 --steps 100
"""

import argparse
import json
import math
import time

import numpy as np
import pyrvo

f32 = np.float32

ap = argparse.ArgumentParser()
ap.add_argument("--agents", type=int, default=250)
ap.add_argument("--steps", type=int, default=100)
a = ap.parse_args()

sim = pyrvo.RVOSimulator()
sim.set_time_step(0.25)
sim.set_agent_defaults(15.0, 10, 10.0, 10.0, 1.5, 2.0)
r = f32(200.0) * f32(max(1.0, a.agents / 250.0))
goals = []
for i in range(a.agents):
    ang = i * 2.0 * math.pi / a.agents
    p = (float(r * f32(math.cos(ang))), float(r * f32(math.sin(ang))))
    sim.add_agent(p)
    goals.append((-p[0], -p[1]))


def prefs():
    for i in range(a.agents):
        p = sim.get_agent_position(i)
        gx, gy = goals[i][0] - p.x, goals[i][1] - p.y
        n = math.hypot(gx, gy)
        if n > 1.0:
            gx, gy = gx / n, gy / n
        sim.set_agent_pref_velocity(i, (gx, gy))


prefs()
sim.do_step()
total = 0.0
for _ in range(a.steps):
    prefs()  # outside the timed region, as in crowd-sim bench
    t = time.perf_counter()
    sim.do_step()
    total += time.perf_counter() - t
print(json.dumps({"peer": "RVO2 2.0.3 (pyrvo 0.4.3)", "agents": a.agents, "steps": a.steps, "ms_per_step": total / a.steps * 1e3}))
