"""The PyTorch example (examples/python/vdn.py) trains a team through parallel_env: a short training
on a small station must leave robots that clean clearly more than random ones, and a stopped
training resumes from its model.pt."""
import importlib.util
import os

import numpy as np
import pytest

import railsan
from conftest import write_station

torch = pytest.importorskip("torch", reason="the VDN example needs python3-torch")

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "vdn.py")


def load_example():
    spec = importlib.util.spec_from_file_location("vdn_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


vdn = load_example()


def train_args(station, out, episodes, seed=1):
    return vdn.parser().parse_args([
        "train", "--map", station, "--robots", "2", "--max-steps", "40", "--episodes", str(episodes),
        "--learn-start", "200", "--eps-steps", "1500", "--train-every", "2", "--sync-every", "100", "--lr", "1e-3",
        "--seed", str(seed), "--out", out, "--log-every", "1000", "--save-every", "5"])


@pytest.fixture
def station(tmp_path):
    # 24 x 32 with a wall: in 40 steps two robots cannot clean it all, so what they choose shows.
    return write_station(str(tmp_path), 24, 32, obstacles=[(8, c) for c in range(4, 12)], name="training")


@pytest.mark.skipif("RAILSAN_SANITIZE_PRELOAD" in os.environ,
                    reason="40 episodes of PyTorch under ASan take 40 s and test PyTorch, not the module; "
                           "the Release suite runs it, and the tests below train through the module here too")
def test_a_short_vdn_training_beats_random_robots(tmp_path, station):
    torch.set_num_threads(1)
    args = train_args(station, str(tmp_path / "vdn"), episodes=40)
    agent = vdn.train(args, log=lambda line: None)
    # Held-out episodes the training never played (it plays episode_seed(1, e)).
    learnt = vdn.evaluate(vdn.vdn_controller(agent), args, 10, seed=777)
    rand = railsan.policies.make("random")
    baseline = vdn.evaluate(lambda env, obs: rand.act(env), args, 10, seed=777)
    left = np.array([r["priority_left"] for r in learnt])
    left_random = np.array([r["priority_left"] for r in baseline])
    # Trained for 15 s here, seeds 1..4 left 32-39 of the priority against random robots' 59.6.
    assert left.mean() < 0.8 * left_random.mean(), (left.mean(), left_random.mean())
    assert (left < left_random).sum() >= 7, list(zip(left, left_random))


def test_a_stopped_training_resumes_from_its_model(tmp_path, station, capsys):
    out = str(tmp_path / "vdn")
    torch.set_num_threads(1)
    vdn.train(train_args(station, out, episodes=5), log=lambda line: None)
    first = torch.load(os.path.join(out, "model.pt"))
    assert first["episodes"] == 5 and len(first["history"]) == 5
    lines = []
    vdn.train(train_args(station, out, episodes=8), log=lines.append)
    assert lines[0].startswith("vdn: resuming") and "after 5 episode(s)" in lines[0]
    second = torch.load(os.path.join(out, "model.pt"))
    assert second["episodes"] == 8
    # The first five episodes' history is kept, and the next three are new ones.
    assert second["history"][:5] == first["history"]
    assert [h["episode"] for h in second["history"]] == list(range(1, 9))
    assert second["steps"] == first["steps"] + sum(h["steps"] for h in second["history"][5:])


def test_a_broken_model_file_is_named(tmp_path, station):
    out = tmp_path / "vdn"
    out.mkdir()
    (out / "model.pt").write_bytes(b"\x80\x04not a model at all")
    with pytest.raises(SystemExit, match=r"model\.pt is not a model vdn\.py wrote"):
        vdn.train(train_args(station, str(out), episodes=1), log=lambda line: None)
    with pytest.raises(SystemExit, match=r"no such model"):
        vdn.main(["eval", "--map", station, "--model", str(tmp_path / "absent.pt")])
    # A model of another team size is refused with the reason, not loaded half.
    vdn.train(train_args(station, str(tmp_path / "two"), episodes=1), log=lambda line: None)
    with pytest.raises(SystemExit, match=r"trained for another team or observation"):
        vdn.main(["eval", "--map", station, "--robots", "3", "--model", str(tmp_path / "two" / "model.pt"),
                  "--episodes", "1"])


def test_episodes_clean_from_the_start_are_counted_and_nothing_breaks(tmp_path, station):
    # A config that sows no dirt: every episode is over before its first step (reset gives no agents).
    args = train_args(station, str(tmp_path / "clean"), episodes=3)
    args.set = ["clusters.probability=0"]
    vdn.train(args, log=lambda line: None)
    saved = torch.load(os.path.join(str(tmp_path / "clean"), "model.pt"))
    assert saved["episodes"] == 3 and [h["steps"] for h in saved["history"]] == [0, 0, 0]
    rows = vdn.evaluate(lambda env, obs: {}, args, 2, seed=5)
    assert [(r["steps"], r["reached_goal"]) for r in rows] == [(0, True), (0, True)]
