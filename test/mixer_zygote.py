"""Start many real mixer node processes cheaply: import once, then fork one child per run.

`python test/mixer_zygote.py RUNS.json` reads a list of {"name", "args", "log"}, and for each forks
a child that runs improper_ros.nodes.mixer_node.main(args) exactly as the `mixer` executable does
(rclpy.init, the node, the spin, the exit code), with stdout and stderr in `log`. The parent never
initialises rclpy, so each child starts DDS from nothing. A child is sent SIGINT once its log shows
`ready`, or killed after `timeout` s; `parallel` children at a time (1: one after the other, in
order). Prints {name: exit code} as JSON. A start then costs the
node's own start-up, not Python's imports (about 0.6 s of CPU of the 0.75 s a `python -m` start takes).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
import traceback
from pathlib import Path

from improper_ros.nodes import mixer_node


def _child(args: list[str], log: str) -> None:
    """In the forked child: the node's main() with fds 1 and 2 on `log`; never returns."""
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    sys.stdout.reconfigure(line_buffering=True)
    code = 0
    try:
        mixer_node.main(args)
    except SystemExit as error:
        code = error.code if isinstance(error.code, int) else (0 if error.code is None else 1)
    except BaseException:  # what the interpreter would print and exit 1 with
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run_all(runs: list[dict], ready: str, timeout: float, parallel: int) -> dict[str, int]:
    pending, running, codes = list(runs), {}, {}
    while pending or running:
        while pending and len(running) < parallel:
            run = pending.pop(0)
            Path(run["log"]).write_bytes(b"")  # there before the child runs: the parent reads it next
            pid = os.fork()
            if pid == 0:
                _child(["--ros-args", *run["args"]], run["log"])
            running[pid] = (run, time.monotonic(), False)
        time.sleep(0.02)
        for pid, (run, started, signalled) in list(running.items()):
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                codes[run["name"]] = os.waitstatus_to_exitcode(status)
                del running[pid]
            elif time.monotonic() - started > timeout:
                os.kill(pid, signal.SIGKILL)
            elif not signalled and ready in Path(run["log"]).read_text(errors="replace"):
                os.kill(pid, signal.SIGINT)
                running[pid] = (run, started, True)
    return codes


if __name__ == "__main__":
    spec = json.loads(Path(sys.argv[1]).read_text())
    print(json.dumps(run_all(spec["runs"], spec["ready"], spec["timeout"], spec["parallel"])))
