"""What a Dask scheduler recorded, read by a client on the scheduler's host (run inside its network namespace).

    python dask_scheduler_records.py watch ADDRESS                  # start the scheduler's task stream
    python dask_scheduler_records.py kill-when-busy ADDRESS NAME PGID   # SIGKILL PGID once worker NAME holds tasks
    python dask_scheduler_records.py collect ADDRESS OUT.json       # its worker removals and finished tasks

`collect` writes the scheduler's own records: every "remove-worker" event (with the tasks the removed
worker was processing), and the task stream (each finished task's key and the worker it finished on).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

from distributed import Client

POLL_SECONDS = 0.01


def _address_of(client: Client, name: str) -> str:
    workers = client.scheduler_info(n_workers=-1)["workers"]
    found = [address for address, info in workers.items() if info["name"] == name]
    if not found:
        raise SystemExit(f"no worker named {name!r} among {[w['name'] for w in workers.values()]}")
    return found[0]


def watch(client: Client) -> None:
    client.get_task_stream()  # the scheduler adds its task-stream plugin on the first request


def kill_when_busy(client: Client, name: str, group: int, timeout: float = 120.0) -> None:
    address = _address_of(client, name)
    deadline = time.monotonic() + timeout
    while not (held := client.processing(workers=[address]).get(address)):
        if time.monotonic() > deadline:
            raise SystemExit(f"{name} held no task for {timeout:.0f} s")
        time.sleep(POLL_SECONDS)
    os.killpg(group, signal.SIGKILL)
    print(json.dumps({"address": address, "held": [str(k) for k in held]}))


def collect(client: Client, out: Path) -> None:
    removals = [message for _, message in client.get_events("all") if message.get("action") == "remove-worker"]
    finished = [{"key": str(record["key"]), "worker": record["worker"]} for record in client.get_task_stream()]
    workers = {info["name"]: address for address, info in client.scheduler_info(n_workers=-1)["workers"].items()}
    out.write_text(json.dumps({
        "removals": [{"worker": m["worker"], "processing": sorted(map(str, m["processing-tasks"])),
                      "expected": m["expected"]} for m in removals],
        "finished": finished, "workers": workers}, indent=1))


def main(argv: list[str]) -> None:
    command, address, *rest = argv
    with Client(address, timeout=30) as client:
        if command == "watch":
            watch(client)
        elif command == "kill-when-busy":
            kill_when_busy(client, rest[0], int(rest[1]))
        elif command == "collect":
            collect(client, Path(rest[0]))
        else:
            raise SystemExit(f"unknown command {command!r}")


if __name__ == "__main__":
    main(sys.argv[1:])
