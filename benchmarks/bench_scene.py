"""MuJoCo steps per second of the full scene, the arm held by its position servos.

No controller in the loop: this is the physics-only ceiling that recording and
replay are compared against. One process, one core. Target: at least the
recording's 30× real time (a scene slower than that alone cannot record at 30×).
"""

from __future__ import annotations

import time

import mujoco
from targets import check, finish

from sim.physics import Physics

TARGET_RTF = 30.0  # the recording's target real-time factor (README), physics alone


def main(seconds: float = 3.0) -> None:
    physics = Physics()
    model, data = physics.model, physics.data
    mujoco.mj_step(model, data, nstep=100)  # warm up
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        mujoco.mj_step(model, data, nstep=500)
        n += 500
    elapsed = time.perf_counter() - start
    rate = n / elapsed
    print(f"scene: nq={model.nq} nv={model.nv} nu={model.nu} ngeom={model.ngeom}")
    print(f"steps/s (arm held by servos, 1 core): {rate:,.0f}")
    dt = model.opt.timestep
    print(f"real-time factor at dt={dt * 1e3:.1f} ms: {rate * dt:.1f}x")
    print(f"contacts at the end: {data.ncon}")
    physics.close()
    check("real-time factor of the physics alone", rate * dt, TARGET_RTF, "x", at_most=False)
    finish()


if __name__ == "__main__":
    main()
