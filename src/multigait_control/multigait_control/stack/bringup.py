"""Bring-up: sim, policy and selector (and optionally a command profile or teleop) as
separate processes on a private ROS domain, shut down together on Ctrl-C.

    python -m multigait_control.stack.bringup --mode lockstep --selector fsm --profile ramp
    python -m multigait_control.stack.bringup --selector fixed --gait trot --frequency 2.4 --teleop

On a ROS 2 machine the launch file ``launch/multigait.launch.py`` does the same.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time

from multigait_control.core.process_env import project_env, reexec_in_project_env
from multigait_control.core.ros_domain import process_domain
from multigait_control.stack.config import StackConfig


def private_env(domain: int | None) -> dict:
    """The environment of the stack's processes: the project's (core.process_env, whatever this
    process's parent had) on ROS domain ``domain`` (None: ROS_DOMAIN_ID, else one that this
    process reserves for its life, core.ros_domain), discovery on this machine only."""
    env = project_env()
    if domain is None:
        domain = int(env["ROS_DOMAIN_ID"]) if env.get("ROS_DOMAIN_ID") else process_domain()
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


#: The processes of the control loop, which ``StackConfig.loop_nice`` puts first.
LOOP_PROCESSES = ("sim", "policy", "selector")


def autogroup_nice(pid: int) -> int | None:
    """The nice of ``pid``'s scheduling group, read from ``/proc/<pid>/autogroup``.

    None where no autogroup applies: a kernel without them (no file), or a process in
    the root group, whose file is empty (PID 1 and a session that never called setsid,
    as under a container's init).
    """
    try:
        with open(f"/proc/{pid}/autogroup") as f:
            fields = f.read().split()  # '/autogroup-N nice K'
    except FileNotFoundError:
        return None
    return int(fields[-1]) if fields else None


def set_priority(pid: int, nice: int) -> str | None:
    """Give process ``pid``, each of its threads and its scheduling group (autogroup) ``nice``.

    The autogroup is the session's: a process spawned with ``start_new_session`` has one
    of its own, so this changes no other process. Returns None when done, else why not
    (no permission, the process is gone); the process runs on either way.
    """
    try:
        # without /proc (not Linux): the main thread, whose nice later threads inherit
        tids = [int(t) for t in os.listdir(f"/proc/{pid}/task")] if os.path.isdir("/proc/self/task") else [pid]
        for tid in tids:
            os.setpriority(os.PRIO_PROCESS, tid, nice)
    except FileNotFoundError:
        return f"process {pid} is gone"
    except (PermissionError, ProcessLookupError) as exc:
        return f"{type(exc).__name__}: {exc}"
    try:
        if autogroup_nice(pid) is None:
            return None  # in the root group: the task nice above is what counts
        for attempt in range(3):
            try:
                with open(f"/proc/{pid}/autogroup", "w") as f:
                    f.write(str(nice))
                break
            except BlockingIOError:
                # without CAP_SYS_ADMIN the kernel takes one autogroup change per 0.1 s
                if attempt == 2:
                    raise
                time.sleep(0.11)
    except FileNotFoundError:
        return f"process {pid} is gone"
    except OSError as exc:
        return f"autogroup: {type(exc).__name__}: {exc}"
    return None


def ros_args(params: dict) -> list[str]:
    out = ["--ros-args"]
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        out += ["-p", f"{k}:={v}"]
    return out


def commands(cfg: StackConfig) -> dict[str, list[str]]:
    py = sys.executable
    sim_params = {"mode": cfg.mode, "terrain": cfg.terrain, "seed": cfg.seed, "init_noise": float(cfg.init_noise),
                  "joint_state_rate": cfg.joint_state_rate, "lockstep_wait_subscribers": cfg.wait_subscribers,
                  **cfg.extra_sim_params}
    lockstep = cfg.mode == "lockstep"
    # A lock-step run with a profile (or an exact re-drive) is deterministic whatever the
    # message timing: every tick's command is stamped from t = 0 and the policy and the
    # selector take the command of their tick's stamp, waiting for it (nodes/profile.py).
    stamped = lockstep and (bool(cfg.profile) or cfg.exact_redrive)
    listeners = max(cfg.wait_subscribers - 1, 0) if lockstep else 0  # beside the policy node
    # The policy and the selector run on the sim's clock (/clock); without use_sim_time they
    # take wall-stamped states and tick on the wall clock, as on a real robot.
    pol_params = {"use_sim_time": True, "lockstep": lockstep, "gaits": cfg.gaits, "stamped_commands": stamped,
                  "lockstep_wait_subscribers": listeners, "cmd_accel": float(cfg.cmd_accel),
                  "switch_blend_s": float(cfg.switch_blend_s)}
    if cfg.policy_dir:
        pol_params["policy_dir"] = cfg.policy_dir
    sel_params = {"use_sim_time": True, "mode": cfg.selector, "gait": cfg.gait, "frequency": cfg.frequency,
                  "lockstep": lockstep, "cmd_accel": float(cfg.cmd_accel),
                  "stamped_commands": stamped, "lockstep_wait_subscribers": listeners + 1 if listeners else 0}
    if cfg.policy_dir:
        sel_params["policy_dir"] = cfg.policy_dir
    out = {
        "sim": [py, "-m", "multigait_sim.sim", *ros_args(sim_params)],
        "policy": [py, "-m", "multigait_control.nodes.policy", *ros_args(pol_params)],
    }
    if cfg.selector != "none":
        out["selector"] = [py, "-m", "multigait_control.nodes.selector", *ros_args(sel_params)]
    if cfg.profile:
        # the policy, the selector and every counted listener (they all take /cmd_vel_stamped)
        n_stamped = 1 + (cfg.selector != "none") + listeners
        extra = ["--start", "0", "--wait-subscribers", str(n_stamped)] if stamped else []
        out["profile"] = [py, "-m", "multigait_control.nodes.profile", cfg.profile, *extra]
    if cfg.foxglove:
        out["foxglove"] = [py, "-m", "multigait_control.nodes.foxglove", *ros_args({"port": cfg.foxglove})]
    return out


class Stack:
    """The running processes; a context manager that always stops them."""

    def __init__(self, cfg: StackConfig, log_dir: str | None = None, quiet: bool = False):
        self.cfg = cfg
        self.env = private_env(cfg.domain)
        self.log_dir = log_dir
        self.quiet = quiet
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs = []
        self._priority_warned = False

    def start(self) -> Stack:
        for name, cmd in commands(self.cfg).items():
            self._spawn(name, cmd)
        return self

    def _spawn(self, name: str, cmd: list[str]) -> None:
        if self.log_dir:
            os.makedirs(self.log_dir, exist_ok=True)
            # a restarted process appends to the log of its first run
            f = open(os.path.join(self.log_dir, f"{name}.log"), "a" if name in self.procs else "w")
            self._logs.append(f)
            out = f
        else:
            out = subprocess.DEVNULL if self.quiet else None
        self.procs[name] = subprocess.Popen(cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                            start_new_session=True)
        # Real time only: a lock-step sim has no deadline and runs as fast as its policy
        # answers, so a higher priority would let it outrun its listeners (a recorder, a
        # probe), which lost 1 kHz states that way (test_e2e, beside a training).
        if name in LOOP_PROCESSES and self.cfg.loop_nice and self.cfg.mode == "realtime":
            # Popen returns once the child has exec'd: threads rclpy starts later inherit
            # the main thread's nice.
            why = set_priority(self.procs[name].pid, self.cfg.loop_nice)
            if why and not self._priority_warned:
                self._priority_warned = True
                print(f"bringup: could not set nice {self.cfg.loop_nice} on {name} ({why}); the control loop "
                      "runs at the default priority and may fall behind under load (--loop-nice 0 silences this)",
                      file=sys.stderr)

    def restart(self, name: str, timeout: float = 5.0) -> None:
        """Stop one process (SIGINT, then SIGKILL after ``timeout`` s) and start it again."""
        p = self.procs[name]
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        self._spawn(name, commands(self.cfg)[name])

    def dead(self) -> dict[str, int]:
        """Processes that exited, name -> return code (a profile that finished counts too)."""
        return {n: p.returncode for n, p in self.procs.items() if p.poll() is not None}

    def failed(self) -> dict[str, int]:
        """``dead()`` less a profile that finished (exit status 0): what should stop a run."""
        return {n: c for n, c in self.dead().items() if n != "profile" or c != 0}

    def stop(self, timeout: float = 5.0) -> dict[str, int]:
        for p in self.procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        deadline = time.monotonic() + timeout
        for p in self.procs.values():
            try:
                p.wait(timeout=max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        for f in self._logs:
            f.close()
        return {n: p.returncode for n, p in self.procs.items()}

    def __enter__(self) -> Stack:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def teleop_log_dir(env: dict | None = None) -> str:
    """Where ``--teleop`` sends the nodes' output when no ``--log-dir`` is given, so that their
    log lines stay out of the teleop's status line: a new ``bringup_<date>_<time>`` folder in
    ROS's log folder (ROS_LOG_DIR, else ROS_HOME/log, else ~/.ros/log)."""
    env = os.environ if env is None else env
    root = env.get("ROS_LOG_DIR") or os.path.join(env.get("ROS_HOME") or os.path.expanduser("~/.ros"), "log")
    return os.path.join(root, time.strftime("bringup_%Y%m%d_%H%M%S"))


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    StackConfig.add_arguments(ap)
    StackConfig.add_foxglove_argument(ap)
    ap.add_argument("--teleop", action="store_true", help="run the keyboard teleop in this terminal")
    ap.add_argument("--log-dir", default=None, help="write each process's output to <dir>/<name>.log "
                    "(with --teleop, by default a new folder in ROS's log folder)")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    if argv is None:
        reexec_in_project_env()  # started by another venv's Python: this one's libraries first
    a = parse_args(argv)
    try:
        cfg = StackConfig.from_args(a)
    except ValueError as exc:
        print(f"bringup: error: {exc}", file=sys.stderr)
        return 2
    log_dir = a.log_dir or (teleop_log_dir() if a.teleop else None)
    stack = Stack(cfg, log_dir=log_dir)

    def on_term(signum, frame):
        raise KeyboardInterrupt

    # SIGTERM (a service manager, a CI timeout) and SIGINT both stop the whole stack; a
    # shell that starts this in the background ignores SIGINT, so SIGINT is re-armed too.
    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    print(f"bringup: ROS_DOMAIN_ID={stack.env['ROS_DOMAIN_ID']} ({', '.join(commands(cfg))}); Ctrl-C stops all")
    if log_dir:
        print(f"bringup: the nodes' output goes to {log_dir}/<name>.log")
    stack.start()
    code = 0
    try:
        if a.teleop:
            code = subprocess.call([sys.executable, "-m", "multigait_control.nodes.teleop"], env=stack.env)
        else:
            while True:
                dead = stack.failed()
                if dead:
                    print(f"bringup: {dead} exited; stopping the stack", file=sys.stderr)
                    code = 1
                    break
                time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        codes = stack.stop()
        print(f"bringup: stopped ({codes})")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
