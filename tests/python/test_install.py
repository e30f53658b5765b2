"""The package as a user installs it: importable from any folder through a .pth file naming
build/python (README), with no PYTHONPATH, and finding its shipped data from there."""
import os
import subprocess
import sys

import railsan

BUILD_PYTHON = os.path.dirname(os.path.dirname(os.path.abspath(railsan.__file__)))


def test_a_pth_file_makes_the_build_folder_importable_from_anywhere(tmp_path):
    site_dir = tmp_path / "site"
    site_dir.mkdir()
    (site_dir / "railsan-build.pth").write_text(BUILD_PYTHON + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    code = ("import site, sys; site.addsitedir(sys.argv[1]); import railsan; "
            "env = railsan.env.parallel_env(robots=2); obs, _ = env.reset(seed=1); "
            "print(railsan.__file__); print(obs['robot_0'].shape); print(railsan.default_map())")
    done = subprocess.run([sys.executable, "-c", code, str(site_dir)], cwd=elsewhere, env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    file, shape, default_map = done.stdout.splitlines()
    assert file == os.path.join(BUILD_PYTHON, "railsan", "__init__.py")
    assert shape == "(4, 21, 21)"
    assert os.path.isfile(default_map) and default_map.endswith("termini.yaml")

