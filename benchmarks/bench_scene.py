"""MuJoCo steps per second of the full scene, the arm held by its position servos.

No controller in the loop: this is the physics-only ceiling that recording and
replay are compared against. One process, one core.
"""

from __future__ import annotations

import time

import mujoco

from sim.physics import Physics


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


if __name__ == "__main__":
    main()
