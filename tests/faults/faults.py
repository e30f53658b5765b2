#!/usr/bin/env python3
"""Network and process faults against the docker-compose deployment (deploy/docker-compose.yml).

Each fault starts its own compose project from the railsan image, injects one kind of fault, and
prints what it injected and what it measured; it fails with a message when the system did not
survive it. Needs a Docker engine, docker-compose, nsenter and iptables on the host (packet loss
and partitions are iptables rules inside one container's network namespace), and the image
(deploy/docker/base-image.sh, then docker build; tests/faults/run.sh does all of it).

    tests/faults/faults.py                      # every fault
    tests/faults/faults.py agent_kill loss      # some of them (names: --list)
"""
import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMPOSE_FILE = os.path.join(ROOT, "deploy", "docker-compose.yml")
IMAGE = os.environ.get("RAILSAN_IMAGE", "railsan:latest")
LOGS = os.environ.get("RAILSAN_FAULT_LOGS", os.path.join(tempfile.gettempdir(), "railsan-fault-logs"))


class FaultFailed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise FaultFailed(message)


def run(args, check_rc=True, **kw):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    if check_rc and p.returncode != 0:
        raise FaultFailed("command failed ({}): {}\n{}".format(p.returncode, " ".join(args), p.stdout[-2000:]))
    return p.stdout


def wait_until(what, predicate, timeout_s, poll_s=0.1):
    """Polls predicate until it returns a true value; returns (value, seconds waited)."""
    start = time.monotonic()
    while True:
        value = predicate()
        if value:
            return value, time.monotonic() - start
        if time.monotonic() - start > timeout_s:
            raise FaultFailed("timed out after {:.0f} s waiting for {}".format(timeout_s, what))
        time.sleep(poll_s)


class Deployment:
    """One compose project: its own network, volumes bound to a scratch folder, torn down after."""

    def __init__(self, name, agents, policy="greedy", episodes=4, server_args="", agent_args="", seed=1):
        self.project = "rsf{}{}".format(name.replace("_", ""), os.getpid())
        self.dir = tempfile.mkdtemp(prefix="railsan-fault-")
        self.runs = os.path.join(self.dir, "runs")
        self.teams = os.path.join(self.dir, "teams")
        os.makedirs(self.runs)
        os.makedirs(self.teams)
        self.agents = agents
        self.files = [COMPOSE_FILE]
        self.env = dict(os.environ)
        self.env.update({
            "RAILSAN_IMAGE": IMAGE,
            "RAILSAN_AGENTS": str(agents),
            "RAILSAN_EPISODES": str(episodes),
            "RAILSAN_SEED": str(seed),
            "RAILSAN_CROWD": "sim",
            "RAILSAN_POLICY": policy,
            "RAILSAN_RUNS": self.runs,
            "RAILSAN_TEAMS": self.teams,
            "RAILSAN_SERVER_ARGS": "--frame-every 0 " + server_args,
            "RAILSAN_AGENT_ARGS": agent_args,
        })

    def compose(self, *args, check_rc=True):
        files = [a for f in self.files for a in ("-f", f)]
        return run(["docker-compose"] + files + ["-p", self.project] + list(args), check_rc=check_rc, env=self.env)

    def up(self):
        self.compose("up", "-d", "--scale", "agent={}".format(self.agents), "server", "agent")

    def container(self, service, index=1):
        # docker-compose 1 names replicas <project>_<service>_<n>; Compose 2, <project>-<service>-<n>.
        for sep in ("_", "-"):
            name = sep.join([self.project, service, str(index)])
            if run(["docker", "ps", "-aq", "-f", "name=^/{}$".format(name)]).strip():
                return name
        raise FaultFailed("no container for {} {}".format(service, index))

    def logs(self, service, index=1):
        return run(["docker", "logs", self.container(service, index)], check_rc=False)

    def state(self, service, index=1):
        out = run(["docker", "inspect", "-f", "{{.State.Status}} {{.State.ExitCode}}", self.container(service, index)])
        status, code = out.split()
        return status, int(code)

    def pid(self, service, index=1):
        return run(["docker", "inspect", "-f", "{{.State.Pid}}", self.container(service, index)]).strip()

    def heartbeat(self):
        """(episode, step) the server is at, from its heartbeat file; None between episodes."""
        out = run(["docker", "exec", self.container("server"), "cat", "/tmp/railsan-heartbeat"], check_rc=False)
        m = re.search(r"episode (\d+) step (\d+)", out)
        return (int(m.group(1)), int(m.group(2))) if m else None

    def iptables(self, service, index, *rule):
        """An iptables command inside one container's network namespace (from the host)."""
        run(["nsenter", "-t", self.pid(service, index), "-n", "iptables"] + list(rule))

    def wait_for_end(self, timeout_s):
        (status, code), waited = wait_until("the server to finish its run",
                                            lambda: (lambda s: s if s[0] == "exited" else None)(self.state("server")),
                                            timeout_s, poll_s=0.5)
        check(code == 0, "the server exited with {}:\n{}".format(code, self.logs("server")[-3000:]))
        return waited

    def read(self, *path):
        with open(os.path.join(self.runs, "run", *path)) as f:
            return f.read()

    def episodes(self):
        rows = [line.split(",") for line in self.read("episodes.csv").splitlines()[1:]]
        return [{"episode": int(r[0]), "robots": int(r[2]), "steps": int(r[4]), "clean": float(r[6])} for r in rows]

    def down(self):
        # Every container's log is kept for a post-mortem (LOGS/<project>/<container>.log).
        keep = os.path.join(LOGS, self.project)
        os.makedirs(keep, exist_ok=True)
        for cid in run(["docker", "ps", "-aq", "-f", "label=com.docker.compose.project=" + self.project],
                       check_rc=False).split():
            name = run(["docker", "inspect", "-f", "{{.Name}}", cid], check_rc=False).strip().lstrip("/")
            with open(os.path.join(keep, name + ".log"), "w") as f:
                f.write(run(["docker", "logs", "-t", cid], check_rc=False))
        self.compose("down", "-v", "--remove-orphans", "-t", "5", check_rc=False)
        shutil.rmtree(self.dir, ignore_errors=True)


def count(text, pattern):
    return len(re.findall(pattern, text))


def wait_mid_episode(d, episode_at_least, step_at_least, timeout_s=120):
    return wait_until("episode {} step {}".format(episode_at_least, step_at_least),
                      lambda: (lambda hb: hb if hb and (hb[0] > episode_at_least or
                                                        (hb[0] == episode_at_least and hb[1] >= step_at_least)) else None)(
                          d.heartbeat()), timeout_s, poll_s=0.2)[0]


# ---- the faults ----

def fault_agent_kill(report):
    """Kill an agent mid-episode, then restart it: detected within 2 s, the episode goes on, and
    the restarted agent rejoins and resumes from its own checkpoint."""
    # Real time (a step every 20 ms) so that the run lasts long enough to be hurt: 5 episodes x 4 s.
    d = Deployment("agent_kill", agents=2, policy="dqn", episodes=5,
                   server_args="--set episode.max_steps=200 --mode realtime --tick-ms 20", agent_args="--dqn-preset small")
    try:
        d.up()
        at = wait_mid_episode(d, 2, 20)
        run(["docker", "kill", "-s", "KILL", d.container("agent", 2)])
        report("injected: SIGKILL to agent 1 (container {}) at episode {} step {}".format(d.container("agent", 2), *at))
        t0 = time.monotonic()
        _, detected = wait_until("the server to notice agent 1 is gone",
                                 lambda: "agent 1 lost" in d.logs("server"), 10)
        report("measured: the server reported agent 1 lost {:.2f} s after the kill".format(detected))
        check(detected <= 2.0, "agent loss detected after {:.2f} s (more than 2 s)".format(detected))
        after = wait_until("the episode to go on without agent 1",
                           lambda: (lambda hb: hb if hb and hb > at and hb[1] >= at[1] + 5 else None)(d.heartbeat()), 15)[0]
        report("measured: the episode went on to episode {} step {} ({:.1f} s after the kill)".format(
            *after, time.monotonic() - t0))
        run(["docker", "start", d.container("agent", 2)])
        report("injected: restarted agent 1")
        _, rejoined = wait_until("agent 1 to rejoin", lambda: count(d.logs("server"), r"agent 1 joined") >= 2, 30)
        # A rejoining agent plays from the next episode, and its learner (with the checkpoint) is
        # made at that episode's start.
        loaded, _ = wait_until("the restarted agent 1 to load its checkpoint", lambda: re.findall(
            r"loaded /teams/agent-1\.ckpt \((\d+) episodes", d.logs("agent", 2)), 20)
        report("measured: agent 1 rejoined {:.1f} s after its restart, from its checkpoint of {} episode(s)".format(
            rejoined, loaded[-1]))
        d.wait_for_end(300)
        eps = d.episodes()
        check([e["episode"] for e in eps] == list(range(1, 6)), "episodes.csv holds {}".format(eps))
        check(eps[-1]["robots"] == 2, "the last episode had {} robot(s), not 2".format(eps[-1]["robots"]))
        report("measured: all 5 episodes recorded once; robots per episode {}".format([e["robots"] for e in eps]))
    finally:
        d.down()


def csv_keys(text, fields):
    rows = [line.split(",") for line in text.splitlines()[1:]]
    keys = [tuple(r[:fields]) for r in rows]
    return keys, len(keys) - len(set(keys))


def fault_server_restart(report):
    """Kill the server mid-episode and restart it: it resumes from its persisted state, the agents
    reconnect, and no checkpoint or result is lost or duplicated."""
    d = Deployment("server_restart", agents=2, policy="dqn", episodes=5,
                   server_args="--set episode.max_steps=200 --mode realtime --tick-ms 20", agent_args="--dqn-preset small")
    try:
        d.up()
        at = wait_mid_episode(d, 2, 50)
        run(["docker", "kill", "-s", "KILL", d.container("server")])
        report("injected: SIGKILL to the server at episode {} step {} (by its heartbeat)".format(*at))
        time.sleep(1.0)
        if d.state("server")[0] != "running":
            run(["docker", "start", d.container("server")])
        report("injected: restarted the server")
        log, waited = wait_until("the server to resume", lambda: (lambda l: l if "resumes at step" in l else None)(
            d.logs("server")), 60)
        m = re.findall(r"episode (\d+)/\d+ resumes at step (\d+)", log)
        check(m, "no resume line in the server log")
        report("measured: the server resumed episode {} at step {} ({:.1f} s after its restart)".format(
            m[-1][0], m[-1][1], waited))
        # The heartbeat is up to a second old: 50 steps at 20 ms.
        check(int(m[-1][0]) == at[0] and 0 < int(m[-1][1]) <= at[1] + 60,
              "resumed at episode {} step {}, killed near {}".format(m[-1][0], m[-1][1], at))
        d.wait_for_end(300)
        eps = d.episodes()
        check([e["episode"] for e in eps] == list(range(1, 6)), "episodes.csv holds {}".format(eps))
        timeline, dup_t = csv_keys(d.read("timeline.csv"), 2)
        steps, dup_s = csv_keys(d.read("steps.csv"), 3)
        expected = sum(e["steps"] + 1 for e in eps)
        check(dup_t == 0 and dup_s == 0, "doubled rows: {} in timeline.csv, {} in steps.csv".format(dup_t, dup_s))
        check(len(timeline) == expected, "timeline.csv has {} rows, the episodes {}".format(len(timeline), expected))
        check(len(steps) == 2 * (expected - 5), "steps.csv has {} rows, expected {}".format(len(steps), 2 * (expected - 5)))
        report("measured: 5 episodes, {} timeline rows and {} step rows, none doubled or missing".format(
            len(timeline), len(steps)))
        for k in (1, 2):
            saved = re.findall(r"saved /teams/agent-{}\.ckpt after (\d+) episode".format(k - 1), d.logs("agent", k))
            check(saved and saved[-1] == "5", "agent {} saved after {} episodes (expected 5)".format(
                k - 1, saved[-1] if saved else "no"))
        report("measured: both agents' checkpoints hold exactly 5 episodes")
    finally:
        d.down()


def fault_partition(report):
    """Cut one agent off the network for 10 s: the run goes on without it, and it rejoins."""
    d = Deployment("partition", agents=2, episodes=6,
                   server_args="--set episode.max_steps=300 --mode realtime --tick-ms 20")
    try:
        d.up()
        at = wait_mid_episode(d, 1, 10)
        for chain, flag in (("INPUT", "-i"), ("OUTPUT", "-o")):
            d.iptables("agent", 1, "-A", chain, flag, "eth0", "-j", "DROP")
        report("injected: every packet to and from agent 0 dropped for 10 s, from episode {} step {}".format(*at))
        _, detected = wait_until("the server to notice agent 0 is cut off", lambda: "agent 0 lost" in d.logs("server"), 10)
        report("measured: the server reported agent 0 lost after {:.2f} s".format(detected))
        time.sleep(max(0.0, 10.0 - detected))
        during = d.heartbeat()
        for chain, flag in (("INPUT", "-i"), ("OUTPUT", "-o")):
            d.iptables("agent", 1, "-D", chain, flag, "eth0", "-j", "DROP")
        report("measured: during the partition the run went from episode {} step {} to {}".format(at[0], at[1], during))
        check(during is None or during > at, "the run stood still during the partition ({} -> {})".format(at, during))
        report("injected: the partition healed")
        _, rejoined = wait_until("agent 0 to rejoin", lambda: count(d.logs("server"), r"agent 0 joined") >= 2, 30)
        report("measured: agent 0 rejoined {:.1f} s after the partition healed".format(rejoined))
        d.wait_for_end(300)
        eps = d.episodes()
        check(len(eps) == 6 and eps[-1]["robots"] == 2, "episodes after the partition: {}".format(eps))
        report("measured: robots per episode {}".format([e["robots"] for e in eps]))
    finally:
        d.down()


def lockstep_results(report, loss):
    d = Deployment("loss{}".format(int(loss * 100)), agents=2, episodes=2, seed=7,
                   server_args="--set episode.max_steps=40 --action-timeout-ms 120000")
    try:
        # The agents first (they wait for a server), their loss rules, then the server: every packet
        # between the server and an agent crosses one agent's filter once, in or out.
        d.compose("up", "-d", "--scale", "agent=2", "agent")
        if loss > 0:
            for index in (1, 2):
                # "! -f": unfragmented packets and first fragments, so that a whole UDP datagram is
                # lost with that probability (as Fast DDS's test transport loses messages). A
                # heatmap frame is 34 KB, 24 IP fragments: dropping each fragment alike would lose
                # 1 - 0.7^24 = 99.98% of the frames at 30%, and the run stalls (seen, and left as a
                # known limit in deploy/README.md).
                for chain, flag in (("INPUT", "-i"), ("OUTPUT", "-o")):
                    d.iptables("agent", index, "-A", chain, flag, "eth0", "!", "-f", "-m", "statistic", "--mode",
                               "random", "--probability", str(loss), "-j", "DROP")
            report("injected: {:.0f}% of the UDP datagrams to and from each agent dropped, from before the server "
                   "started".format(100 * loss))
        d.compose("up", "-d", "--no-recreate", "server")
        dropped = {}

        def ended():
            # The rules' counters while the agents live (they leave with the run).
            for i in (1, 2):
                out = run(["nsenter", "-t", d.pid("agent", i), "-n", "iptables", "-L", "-v", "-n", "-x"], check_rc=False)
                n = sum(int(x) for x in re.findall(r"^\s*(\d+)\s+\d+\s+DROP", out, re.M))
                if n:
                    dropped[i] = n
            status = d.state("server")
            return status if status[0] == "exited" else None

        (status, code), took = wait_until("the lossy run to finish", ended, 900, poll_s=1.0)
        check(code == 0, "the server exited with {}".format(code))
        if loss > 0:
            report("measured: {} packets dropped by the rules".format(sum(dropped.values())))
        server_log = d.logs("server")
        report("measured: agents lost during the run: {}; steps without every action: {}".format(
            count(server_log, r"agent \d+ lost"), re.findall(r'"steps_with_missing_actions": (\d+)', d.read("summary.json"))))
        return d.read("episodes.csv"), d.read("timeline.csv"), d.read("steps.csv"), took
    finally:
        d.down()


def fault_loss(report):
    """Packet loss of 10% and 30%: lockstep results identical to the loss-free run's."""
    base = lockstep_results(report, 0.0)
    report("measured: loss-free run of 2 episodes x 40 steps in {:.1f} s".format(base[3]))
    for loss in (0.1, 0.3):
        lossy = lockstep_results(report, loss)
        same = [name for name, a, b in zip(("episodes.csv", "timeline.csv", "steps.csv"), base, lossy) if a == b]
        report("measured: with {:.0f}% loss the run took {:.1f} s; identical to the loss-free run: {}".format(
            100 * loss, lossy[3], ", ".join(same) or "nothing"))
        check(len(same) == 3, "results differ from the loss-free run with {:.0f}% loss".format(100 * loss))


def fault_restart_storm(report):
    """Agents killed and restarted again and again during a run: the server never wedges."""
    d = Deployment("storm", agents=3, episodes=15,
                   server_args="--set episode.max_steps=100 --mode realtime --tick-ms 20")
    try:
        d.up()
        wait_mid_episode(d, 1, 5)
        rng = random.Random(3)
        kills = 0
        start = time.monotonic()
        while time.monotonic() - start < 20:
            k = rng.randint(1, 3)
            run(["docker", "kill", "-s", "KILL", d.container("agent", k)], check_rc=False)
            time.sleep(rng.uniform(0.2, 1.5))
            run(["docker", "start", d.container("agent", k)], check_rc=False)
            kills += 1
            time.sleep(rng.uniform(0.2, 1.0))
        hb = d.heartbeat()
        report("injected: {} kill-and-restart cycles of random agents in 20 s".format(kills))
        health = run(["docker", "exec", d.container("server"), "railsan-entrypoint", "health"], check_rc=False)
        report("measured: the server is at {}; its health check says: {}".format(hb, health.strip().splitlines()[-1]))
        took = d.wait_for_end(300)
        eps = d.episodes()
        check(len(eps) == 15, "the run recorded {} of 15 episodes".format(len(eps)))
        report("measured: the run finished {:.1f} s after the storm with all 15 episodes; lost agents reported: {}".format(
            took, count(d.logs("server"), r"agent \d+ lost")))
    finally:
        d.down()


def fault_deployment(report):
    """The deployment as shipped: server, wifi and agents with the compose file's defaults (the
    WiFi crowd); the server folds railsan-wifi's clusters, and every container is healthy."""
    # Real time (50 ms steps, 15 s in all) so that the health checks (every 5 s) see the run.
    d = Deployment("deployment", agents=2, episodes=3,
                   server_args="--set episode.max_steps=100 --mode realtime --tick-ms 50")
    d.env.update({"RAILSAN_CROWD": "wifi", "RAILSAN_WIFI_SPEED": "60"})
    try:
        d.compose("up", "-d", "--scale", "agent=2")
        health, waited = wait_until("every container to be healthy", lambda: (lambda h: h if all(
            x == "healthy" for x in h.values()) else None)({c: run(
                ["docker", "inspect", "-f", "{{if .State.Health}}{{.State.Health.Status}}{{else}}healthy{{end}}", c],
                check_rc=False).strip() for c in (d.container("server"), d.container("agent", 1),
                                                  d.container("agent", 2))}), 60, poll_s=0.5)
        report("measured: server and agents healthy {:.1f} s after `up` ({})".format(waited, ", ".join(sorted(health))))
        took = d.wait_for_end(180)
        summary = json.loads(d.read("summary.json"))
        wifi = summary.get("wifi", {})
        check(summary.get("crowd") == "wifi", "the server's crowd was {}".format(summary.get("crowd")))
        check(wifi.get("observations", 0) >= 1 and wifi.get("updates_folded", 0) >= 2,
              "railsan-wifi's updates did not reach the heatmap: {}".format(wifi))
        report("measured: 3 episodes in {:.1f} s; the server got {} cluster update(s) from the wifi container and "
               "folded {} cluster(s) in {} fold(s)".format(took, wifi["observations"], wifi["clusters_folded"],
                                                         wifi["updates_folded"]))
    finally:
        d.down()


def fault_discovery(report):
    """Several hosts: every process a client of a Discovery Server container, each container with
    its own address; the run completes, and the clients' discovery goes through that server."""
    d = Deployment("discovery", agents=2, episodes=2, server_args="--set episode.max_steps=40")
    d.files = [COMPOSE_FILE, os.path.join(ROOT, "deploy", "docker-compose.discovery.yml")]
    try:
        d.compose("up", "-d", "discovery")
        # A counting rule (ACCEPT: it changes nothing) on the discovery server's port.
        d.iptables("discovery", 1, "-A", "INPUT", "-p", "udp", "--dport", "11811", "-j", "ACCEPT")
        d.compose("up", "-d", "--no-recreate", "--scale", "agent=2", "server", "agent")
        # Read while they run: an exited container has no address.
        addresses = [run(["docker", "inspect", "-f", "{{range .NetworkSettings.Networks}}{{.IPAddress}} {{end}}",
                          d.container(s, i)]).strip()
                     for s, i in (("discovery", 1), ("server", 1), ("agent", 1), ("agent", 2))]
        took = d.wait_for_end(120)
        eps = d.episodes()
        check(len(eps) == 2 and all(e["robots"] == 2 for e in eps), "episodes: {}".format(eps))
        out = run(["nsenter", "-t", d.pid("discovery", 1), "-n", "iptables", "-L", "INPUT", "-v", "-n", "-x"])
        to_ds = sum(int(n) for n in re.findall(r"^\s*(\d+)\s+\d+\s+ACCEPT.*dpt:11811", out, re.M))
        check(to_ds > 0, "no packet reached the discovery server's port 11811")
        report("measured: 2 episodes with 2 robots in {:.1f} s across 4 containers ({}); {} packets to the "
               "discovery server's port".format(took, ", ".join(addresses), to_ds))
    finally:
        d.down()


def fault_secure(report):
    """DDS-Security in containers (deploy/docker-compose.secure.yml, a PKI of make-pki.sh): the
    secured fleet completes its episodes, and a container on the same network without a
    certificate never receives the station map nor joins."""
    d = Deployment("secure", agents=2, episodes=2, server_args="--set episode.max_steps=40")
    d.files = [COMPOSE_FILE, os.path.join(ROOT, "deploy", "docker-compose.secure.yml")]
    pki = os.path.join(d.dir, "pki")
    run([os.path.join(ROOT, "deploy", "security", "make-pki.sh"), pki, "--agents", "2"])
    d.env["RAILSAN_PKI"] = pki
    outsider = d.project + "_outsider"
    try:
        d.compose("up", "-d", "--scale", "agent=2", "server", "agent")
        network = run(["docker", "inspect", "-f", "{{range $k, $v := .NetworkSettings.Networks}}{{$k}}{{end}}",
                       d.container("server")]).strip()
        run(["docker", "run", "-d", "--name", outsider, "--network", network, "-e", "RAILSAN_AGENT_ID=5",
             "-e", "RAILSAN_POLICY=greedy", IMAGE, "agent"])
        took = d.wait_for_end(120)
        eps = d.episodes()
        check(len(eps) == 2 and all(e["robots"] == 2 for e in eps), "episodes: {}".format(eps))
        log = run(["docker", "logs", outsider], check_rc=False)
        check("waiting for the server's map" in log, "the outsider did not start: {}".format(log[-400:]))
        check("got station" not in log, "the outsider without a certificate received the station map")
        check("agent 5" not in d.logs("server"), "the server heard of the outsider's agent 5")
        report("measured: 2 secured episodes with 2 robots in {:.1f} s; the outsider container on the same network "
               "got no map and was never heard of".format(took))
    finally:
        run(["docker", "rm", "-f", outsider], check_rc=False)
        d.down()


FAULTS = {
    "deployment": fault_deployment,
    "agent_kill": fault_agent_kill,
    "server_restart": fault_server_restart,
    "partition": fault_partition,
    "loss": fault_loss,
    "restart_storm": fault_restart_storm,
    "discovery": fault_discovery,
    "secure": fault_secure,
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("faults", nargs="*", help="faults to run (default: all)")
    parser.add_argument("--list", action="store_true", help="list the faults and exit")
    args = parser.parse_args()
    if args.list:
        for name, f in FAULTS.items():
            print("{:14s} {}".format(name, " ".join(f.__doc__.split())))
        return 0
    unknown = [n for n in args.faults if n not in FAULTS]
    if unknown:
        parser.error("unknown fault(s) {} (--list shows them)".format(", ".join(unknown)))
    failed = []
    for name in args.faults or list(FAULTS):
        print("== fault {}: {}".format(name, " ".join(FAULTS[name].__doc__.split())), flush=True)
        start = time.monotonic()
        try:
            FAULTS[name](lambda line: print("   " + line, flush=True))
            print("   PASS ({:.0f} s)".format(time.monotonic() - start), flush=True)
        except FaultFailed as e:
            print("   FAIL: {}".format(e), flush=True)
            failed.append(name)
    print("faults: {} passed, {} failed{}".format(len(args.faults or FAULTS) - len(failed), len(failed),
                                                  " ({})".format(", ".join(failed)) if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
