"""Camera frames per second at 64x64: PyBullet's TinyRenderer on its KUKA scene next to
iil's ray caster on KukaReach, in one run, both pinned to one core.

    python -m venv venv && venv/bin/pip install pybullet numpy
    venv/bin/python benchmarks/kuka_render.py [--frames 2000] [--size 64]

PyBullet scene: pybullet_data's kuka_iiwa/model.urdf (triangle meshes), its table and a small
sphere, a camera at the pose KukaReach uses. Ours: the `kuka_render` example (release build),
which prints JSON: the env's renderer (fixed bodies cached in a background layer, as every
env step renders) and the same image in one pass (every collider every frame, as PyBullet
does). The script prints the rates and the ratios. `--png PATH` saves PyBullet's frame.
"""

import argparse
import json
import os
import pathlib
import subprocess
import time

import pybullet as p
import pybullet_data

ROOT = pathlib.Path(__file__).resolve().parent.parent
# KukaReach's camera (crates/iil-envs/src/kuka/reach.rs).
EYE, LOOK_AT, FOV_Y = [1.6, 0.6, 1.05], [0.38, 0.0, 0.28], 44.0


def pybullet_fps(frames: int, size: int, png: str | None) -> float:
    client = p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    p.loadURDF("kuka_iiwa/model.urdf", [0, 0, 0], useFixedBase=True)
    p.loadURDF("table/table.urdf", [0.5, 0, -0.625])
    sphere = p.createVisualShape(p.GEOM_SPHERE, radius=0.03, rgbaColor=[0.1, 0.85, 0.2, 1])
    p.createMultiBody(baseVisualShapeIndex=sphere, basePosition=[0.65, 0.2, 0.03])
    for joint, angle in enumerate([0.0, 0.6, 0.0, -1.3, 0.0, 1.2, 0.0]):
        p.resetJointState(0, joint, angle)
    view = p.computeViewMatrix(EYE, LOOK_AT, [0, 0, 1])
    projection = p.computeProjectionMatrixFOV(FOV_Y, 1.0, 0.05, 10.0)
    render = lambda: p.getCameraImage(size, size, view, projection, renderer=p.ER_TINY_RENDERER)
    for _ in range(20):
        render()
    start = time.perf_counter()
    for _ in range(frames):
        render()
    seconds = time.perf_counter() - start
    if png:
        import numpy as np
        import zlib, struct
        rgb = np.reshape(render()[2], (size, size, 4))[:, :, :3].astype(np.uint8)
        raw = b"".join(b"\x00" + row.tobytes() for row in rgb)
        chunk = lambda tag, data: struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
        header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
        pathlib.Path(png).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    p.disconnect(client)
    return frames / seconds


def iil_fps(frames: int, size: int) -> dict:
    build = ["cargo", "build", "--release", "-q", "-p", "iil-envs", "--example", "kuka_render"]
    subprocess.run(build, cwd=ROOT, check=True)
    binary = ROOT / "target" / "release" / "examples" / "kuka_render"
    out = subprocess.run(
        [str(binary), "--frames", str(frames), "--size", str(size)],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--png", help="save PyBullet's frame here")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    ours = iil_fps(args.frames, args.size)
    theirs = pybullet_fps(args.frames, args.size, args.png)
    result = {
        "size": args.size,
        "frames": args.frames,
        "pybullet_tiny_renderer_fps": round(theirs, 1),
        "iil_ray_caster_fps": round(ours["frames_per_second"], 1),
        "iil_ray_caster_one_pass_fps": round(ours["frames_per_second_one_pass"], 1),
        "ratio_iil_over_pybullet": round(ours["frames_per_second"] / theirs, 2),
        "ratio_iil_one_pass_over_pybullet": round(ours["frames_per_second_one_pass"] / theirs, 2),
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
