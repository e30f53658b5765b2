#!/usr/bin/python3
"""Value decomposition (VDN, Sunehag et al. 2018) for railsan's robots, in PyTorch, through
railsan.env.parallel_env: something railsan's C++ learners do not have.

One network is shared by every robot; it sees the robot's own `window` observation and a one-hot
robot id, and the team's Q is the sum of the robots' Qs for their actions, trained against the team
reward (the sum of Eq. (2) over the robots) with a target network, Double-DQN bootstrapping and a
replay buffer of joint transitions. The C++ learners, as the paper's, each learn alone from their
own reward.

    examples/python/vdn.py train --robots 2 --episodes 300 --out runs/vdn-2r      # resumes from --out
    examples/python/vdn.py eval  --robots 2 --model runs/vdn-2r/model.pt --episodes 20

Needs Debian's python3-torch; the railsan module itself does not. docs/python.md has the comparison
with the shipped C++ team and greedy robots.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn as nn
except ImportError:  # pragma: no cover
    sys.exit("vdn.py needs PyTorch: apt-get install python3-torch")

import railsan

HELD_OUT_SEED = 1_000_003  # railsan eval's held-out run seed


class QNet(nn.Module):
    """The shared per-robot Q network: two convolutions over the window, the robot id beside them."""

    def __init__(self, obs_shape, robots, hidden=128):
        super().__init__()
        c, h, w = obs_shape
        self.robots = robots
        self.conv = nn.Sequential(nn.Conv2d(c, 16, 3, stride=2), nn.ReLU(), nn.Conv2d(16, 32, 3, stride=2), nn.ReLU(),
                                  nn.Flatten())
        with torch.no_grad():
            flat = self.conv(torch.zeros(1, c, h, w)).shape[1]
        self.head = nn.Sequential(nn.Linear(flat + robots, hidden), nn.ReLU(), nn.Linear(hidden, 8))

    def forward(self, obs, ids):
        """obs: (B, c, h, w); ids: (B,) robot indices. Returns (B, 8)."""
        one_hot = torch.nn.functional.one_hot(ids, self.robots).float()
        return self.head(torch.cat([self.conv(obs), one_hot], dim=1))


class JointReplay:
    """Joint transitions (every robot's observation and action, the team reward) in a ring."""

    def __init__(self, capacity, robots, obs_shape, seed):
        self.obs = np.zeros((capacity, robots) + obs_shape, np.float16)
        self.next_obs = np.zeros_like(self.obs)
        self.actions = np.zeros((capacity, robots), np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminal = np.zeros(capacity, np.float32)
        self.capacity, self.size, self.at = capacity, 0, 0
        self.rng = np.random.default_rng(seed)

    def add(self, obs, actions, reward, next_obs, terminal):
        i = self.at
        self.obs[i], self.actions[i], self.rewards[i], self.next_obs[i], self.terminal[i] = (
            obs, actions, reward, next_obs, terminal)
        self.at = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, n):
        idx = self.rng.integers(0, self.size, n)
        return (torch.from_numpy(self.obs[idx].astype(np.float32)), torch.from_numpy(self.actions[idx]),
                torch.from_numpy(self.rewards[idx]), torch.from_numpy(self.next_obs[idx].astype(np.float32)),
                torch.from_numpy(self.terminal[idx]))


class VDN:
    def __init__(self, obs_shape, robots, lr=5e-4, gamma=0.99, seed=1):
        torch.manual_seed(seed)
        self.robots, self.gamma = robots, gamma
        self.online = QNet(obs_shape, robots)
        self.target = QNet(obs_shape, robots)
        self.target.load_state_dict(self.online.state_dict())
        self.optimiser = torch.optim.Adam(self.online.parameters(), lr=lr)
        self.updates = 0

    def q_values(self, net, obs):
        """obs: (B, k, c, h, w) -> (B, k, 8), each robot with its id."""
        b, k = obs.shape[:2]
        ids = torch.arange(k).repeat(b)
        return net(obs.reshape((b * k,) + tuple(obs.shape[2:])), ids).reshape(b, k, 8)

    def act(self, obs, epsilon, rng):
        """obs: (k, c, h, w) numpy; epsilon-greedy per robot."""
        with torch.no_grad():
            q = self.q_values(self.online, torch.from_numpy(obs[None]))[0]
        greedy = q.argmax(dim=1).numpy()
        explore = rng.random(self.robots) < epsilon
        return np.where(explore, rng.integers(0, 8, self.robots), greedy)

    def update(self, batch):
        obs, actions, rewards, next_obs, terminal = batch
        q = self.q_values(self.online, obs).gather(2, actions[..., None])[..., 0].sum(dim=1)  # Q_tot
        with torch.no_grad():
            best = self.q_values(self.online, next_obs).argmax(dim=2, keepdim=True)
            q_next = self.q_values(self.target, next_obs).gather(2, best)[..., 0].sum(dim=1)
            y = rewards + self.gamma * (1.0 - terminal) * q_next
        loss = torch.nn.functional.smooth_l1_loss(q, y)
        self.optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.online.parameters(), 10.0)
        self.optimiser.step()
        self.updates += 1
        return float(loss)

    def sync(self):
        self.target.load_state_dict(self.online.state_dict())

    def state_dict(self):
        return {"online": self.online.state_dict(), "target": self.target.state_dict(),
                "optimiser": self.optimiser.state_dict(), "updates": self.updates}

    def load_state_dict(self, d):
        self.online.load_state_dict(d["online"])
        self.target.load_state_dict(d["target"])
        self.optimiser.load_state_dict(d["optimiser"])
        self.updates = d["updates"]


def load_model(path):
    """A model.pt this script wrote; exits naming the file when it is missing, truncated or not one."""
    try:
        saved = torch.load(path)
    except FileNotFoundError:
        sys.exit(f"vdn: {path}: no such model (vdn.py train --out DIR writes DIR/model.pt)")
    except Exception as e:  # torch raises pickle, zip and EOF errors of many kinds for a broken file
        sys.exit(f"vdn: {path} is not a model vdn.py wrote ({type(e).__name__}: {e})")
    if not isinstance(saved, dict) or not {"agent", "episodes", "steps", "history"} <= set(saved):
        sys.exit(f"vdn: {path} is not a model vdn.py wrote (no agent, episodes, steps and history in it)")
    return saved


def make_env(args):
    return railsan.env.parallel_env(robots=args.robots, map=args.map, overrides=args.set, max_steps=args.max_steps)


def stack(observations, agents):
    return np.stack([observations[a] for a in agents])


def train(args, log=print):
    """Trains (or resumes from args.out/model.pt) for args.episodes episodes in all; returns the agent."""
    env = make_env(args)
    agents = env.possible_agents
    shape = env.observation_space(agents[0]).shape
    torch.set_num_threads(args.threads)
    agent = VDN(shape, len(agents), lr=args.lr, seed=args.seed)
    replay = JointReplay(args.replay, len(agents), shape, args.seed)
    rng = np.random.default_rng(args.seed)
    done_episodes, steps_total, history = 0, 0, []
    model = os.path.join(args.out, "model.pt") if args.out else None
    if model and os.path.exists(model):
        saved = load_model(model)
        try:
            agent.load_state_dict(saved["agent"])
        except RuntimeError as e:
            sys.exit(f"vdn: {model} was trained for another team or observation ({str(e).splitlines()[0]}); "
                     "give a new --out")
        done_episodes, steps_total, history = saved["episodes"], saved["steps"], saved["history"]
        rng = np.random.default_rng([args.seed, done_episodes])
        log(f"vdn: resuming {model} after {done_episodes} episode(s)")
    start = time.time()
    while done_episodes < args.episodes:
        obs, _ = env.reset(seed=railsan.episode_seed(args.seed, done_episodes + 1))
        if not env.agents:  # clean before the first step (a config that sows little dirt): nothing to learn
            done_episodes += 1
            history.append({"episode": done_episodes, "steps": 0, "clean_fraction": env.clean_fraction, "return": 0.0})
            continue
        o, ret = stack(obs, agents), 0.0
        while env.agents:
            epsilon = max(args.eps_end, 1.0 - steps_total / args.eps_steps * (1.0 - args.eps_end))
            a = agent.act(o, epsilon, rng)
            obs, rewards, terms, truncs, infos = env.step({ag: int(a[k]) for k, ag in enumerate(agents)})
            o2 = stack(obs, agents)
            r = sum(rewards.values())
            replay.add(o, a, r * args.reward_scale, o2, float(any(terms.values())))
            o, ret = o2, ret + r
            steps_total += 1
            if replay.size >= args.learn_start and steps_total % args.train_every == 0:
                agent.update(replay.sample(args.batch))
                if agent.updates % args.sync_every == 0:
                    agent.sync()
        done_episodes += 1
        info = infos[agents[0]]
        history.append({"episode": done_episodes, "steps": env.steps, "clean_fraction": info["clean_fraction"],
                        "return": ret})
        if done_episodes % args.log_every == 0:
            recent = history[-args.log_every:]
            log(f"vdn: episode {done_episodes}: steps {np.mean([h['steps'] for h in recent]):.1f}, clean "
                f"{np.mean([h['clean_fraction'] for h in recent]):.3f}, return {np.mean([h['return'] for h in recent]):.1f}, "
                f"epsilon {epsilon:.3f}, {steps_total} steps, {time.time() - start:.0f} s")
        if model and done_episodes % args.save_every == 0:
            save(model, agent, done_episodes, steps_total, history, args)
    if model:
        save(model, agent, done_episodes, steps_total, history, args)
    return agent


def save(model, agent, episodes, steps, history, args):
    os.makedirs(os.path.dirname(model), exist_ok=True)
    tmp = model + ".tmp"
    torch.save({"agent": agent.state_dict(), "episodes": episodes, "steps": steps, "history": history,
                "args": vars(args)}, tmp)
    os.replace(tmp, model)  # the old model or the new one, never half of one


def evaluate(controller_act, args, episodes, seed=HELD_OUT_SEED):
    """Steps to the goal, clean fraction and priority left of greedy play on railsan eval's held-out
    episodes: episode e from railsan.episode_seed(seed, e)."""
    env = make_env(args)
    rows = []
    for e in range(1, episodes + 1):
        obs, _ = env.reset(seed=railsan.episode_seed(seed, e))
        while env.agents:
            obs, _, _, _, _ = env.step(controller_act(env, obs))
        rows.append({"episode": e, "steps": env.steps, "reached_goal": env.core.reached_goal,
                     "clean_fraction": env.clean_fraction, "priority_left": env.priority_left})
    return rows


def vdn_controller(agent):
    def act(env, obs):
        a = agent.act(stack(obs, env.possible_agents), 0.0, np.random.default_rng(0))
        return {ag: int(a[k]) for k, ag in enumerate(env.possible_agents)}
    return act


def summary(rows):
    steps = np.array([r["steps"] for r in rows], float)
    return {"episodes": len(rows), "steps_mean": float(steps.mean()), "steps_sd": float(steps.std(ddof=1)) if len(rows) > 1 else 0.0,
            "reached": int(sum(r["reached_goal"] for r in rows)),
            "clean_fraction_mean": float(np.mean([r["clean_fraction"] for r in rows])),
            "priority_left_mean": float(np.mean([r["priority_left"] for r in rows]))}


def parser():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    for name in ("train", "eval"):
        s = sub.add_parser(name)
        s.add_argument("--robots", type=int, default=2)
        s.add_argument("--map", default=None, help="a ROS map YAML (default: Roma Termini)")
        s.add_argument("--set", action="append", default=[], help="a config override section.key=value")
        s.add_argument("--max-steps", type=int, default=None)
        s.add_argument("--seed", type=int, default=1)
        s.add_argument("--threads", type=int, default=1, help="PyTorch's threads")
        s.add_argument("--episodes", type=int, default=300 if name == "train" else 20)
    t = sub.choices["train"]
    t.add_argument("--out", default="runs/vdn", help="model.pt is written (and resumed from) here")
    t.add_argument("--lr", type=float, default=5e-4)
    t.add_argument("--batch", type=int, default=32)
    t.add_argument("--replay", type=int, default=30_000)
    t.add_argument("--learn-start", type=int, default=1_000)
    t.add_argument("--train-every", type=int, default=4)
    t.add_argument("--sync-every", type=int, default=500, help="updates between target syncs")
    t.add_argument("--eps-steps", type=int, default=20_000)
    t.add_argument("--eps-end", type=float, default=0.05)
    t.add_argument("--reward-scale", type=float, default=0.1)
    t.add_argument("--log-every", type=int, default=10)
    t.add_argument("--save-every", type=int, default=10)
    e = sub.choices["eval"]
    e.add_argument("--model", required=True)
    e.add_argument("--eval-seed", type=int, default=HELD_OUT_SEED)
    e.add_argument("--compare", action="store_true", help="also greedy and the shipped C++ team on the same episodes")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if args.command == "train":
        train(args)
        return 0
    saved = load_model(args.model)
    env = make_env(args)
    agent = VDN(env.observation_space(env.possible_agents[0]).shape, len(env.possible_agents))
    try:
        agent.load_state_dict(saved["agent"])
    except RuntimeError as e:
        sys.exit(f"vdn: {args.model} was trained for another team or observation ({str(e).splitlines()[0]})")
    results = {"vdn": summary(evaluate(vdn_controller(agent), args, args.episodes, args.eval_seed))}
    if args.compare:
        greedy = railsan.policies.make("greedy")
        results["greedy"] = summary(evaluate(lambda env, obs: greedy.act(env), args, args.episodes, args.eval_seed))
        if args.map is None:
            team = railsan.teams.load(railsan.teams.shipped(args.robots))
            results["shipped C++ team"] = summary(evaluate(lambda env, obs: team.act(env), args, args.episodes, args.eval_seed))
    print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
