"""Shared helpers of the railsan module's suite (ctest runs it with PYTHONPATH=build/python and
RAILSAN_BIN_DIR=build/bin: tests/CMakeLists.txt)."""
import os
import subprocess

import numpy as np
import pytest

import railsan

BIN_DIR = os.environ.get("RAILSAN_BIN_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin"))
# Sanitized builds run slower (tests/sanitize.sh sets 5).
TIME_SCALE = float(os.environ.get("RAILSAN_TEST_TIME_SCALE", "1"))


def write_station(folder, rows, cols, obstacles=(), name="small"):
    """A ROS map_server station of rows x cols free cells with obstacle cells (r, c) given; returns its YAML."""
    image = np.full((rows, cols), 254, np.uint8)  # free (white)
    for r, c in obstacles:
        image[r, c] = 0  # occupied (black)
    pgm = os.path.join(folder, f"{name}.pgm")
    with open(pgm, "wb") as f:
        f.write(f"P5\n{cols} {rows}\n255\n".encode("ascii"))
        f.write(image.tobytes())
    yaml = os.path.join(folder, f"{name}.yaml")
    with open(yaml, "w") as f:
        f.write(f"image: {name}.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml


@pytest.fixture
def small_map(tmp_path):
    """A 16 x 20 station with a wall segment: small enough for quick episodes."""
    return write_station(str(tmp_path), 16, 20, obstacles=[(8, c) for c in range(4, 12)])


def child_environment():
    """The environment of the railsan processes a test starts: the suite's, except that under the
    sanitizers (tests/python/run.sh) the preloaded runtimes and the interpreter's leak setting are
    the interpreter's alone (the executables link their own runtimes)."""
    env = dict(os.environ)
    if "RAILSAN_CHILD_ASAN_OPTIONS" in env:
        env.pop("LD_PRELOAD", None)
        env["ASAN_OPTIONS"] = env.pop("RAILSAN_CHILD_ASAN_OPTIONS")
    return env


def railsan_cli(*args, timeout=120):
    """Runs build/bin/railsan; returns the completed process (check=True: a failure raises with its stderr)."""
    exe = os.path.join(BIN_DIR, "railsan")
    done = subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout * TIME_SCALE,
                          env=child_environment())
    if done.returncode != 0:
        raise AssertionError(f"railsan {' '.join(args)} exited {done.returncode}:\n{done.stderr[-4000:]}")
    return done


def read_csv(path):
    import csv
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
