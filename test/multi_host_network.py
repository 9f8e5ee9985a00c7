"""Hosts as network namespaces for the multi-host test: three hosts on one bridge, nothing else.

Every name carries a random per-run suffix, so runs (and other agents' namespaces) cannot clash; the
hosts' addresses are on a private /24 that exists only on this bridge, which lives in a namespace of its
own. The root namespace is never touched: veth pairs are created inside the bridge namespace with
their peer end placed straight into the host's namespace. Multicast is on for every link (Fast DDS's
SUBNET discovery), with a route for 224.0.0.0/4 on each host and no other route, so no address
outside the subnet is reachable.
"""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field


def namespaces_unavailable() -> str | None:
    """Why `ip netns` cannot be used here (None: it can)."""
    if shutil.which("ip") is None:
        return "iproute2's `ip` is not installed"
    if os.geteuid() != 0:
        return "creating network namespaces (ip netns add) needs root"
    probe = f"imr-probe-{secrets.token_hex(3)}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True, check=False)
    if made.returncode != 0:
        return f"ip netns add failed: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], check=False)
    return None


def run(command: Sequence[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)}: {done.stderr.strip()}")


def ip(*args: str) -> None:
    run(["ip", *args])


@dataclass
class Network:
    """Hosts (namespace per host name) on one bridge; `address[host]` is the host's IPv4 address."""

    suffix: str
    hosts: dict[str, str] = field(default_factory=dict)  # host -> namespace
    address: dict[str, str] = field(default_factory=dict)

    @property
    def bridge_namespace(self) -> str:
        return f"imr-{self.suffix}-bridge"

    def launcher(self, host: str) -> list[str]:
        """Command prefix that runs a process on `host` (ip netns exec replaces itself with it)."""
        return ["ip", "netns", "exec", self.hosts[host]]

    def set_link(self, host: str, up: bool) -> None:
        ip("-n", self.hosts[host], "link", "set", "eth0", "up" if up else "down")

    def set_multicast(self, host: str, on: bool) -> None:
        """Whether the bridge forwards multicast to and from the host's port (its `mcast_flood`).

        The bridge floods all multicast (snooping is off), so with every port's flooding off no multicast
        crosses it; unicast still does. Neither the link's multicast flag nor a missing route would stop
        Fast DDS, which picks the outgoing interface itself (IP_MULTICAST_IF).
        """
        ip("-n", self.bridge_namespace, "link", "set", f"to-{host}", "type", "bridge_slave", "mcast_flood",
           "on" if on else "off")


@contextmanager
def bridged_hosts(names: Sequence[str]) -> Iterator[Network]:
    """Namespaces `imr-<suffix>-<name>` joined by a bridge; all of them are deleted on exit, also on failure."""
    net = Network(secrets.token_hex(3))
    subnet = f"10.254.{secrets.randbelow(256)}"
    made: list[str] = []
    try:
        for namespace in (net.bridge_namespace, *(f"imr-{net.suffix}-{n}" for n in names)):
            ip("netns", "add", namespace)
            made.append(namespace)
        bridge = net.bridge_namespace
        ip("-n", bridge, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        ip("-n", bridge, "link", "set", "br0", "up")
        for i, name in enumerate(names, start=1):
            namespace = f"imr-{net.suffix}-{name}"
            net.hosts[name] = namespace
            net.address[name] = f"{subnet}.{i}"
            port = f"to-{name}"
            ip("-n", bridge, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", namespace)
            ip("-n", bridge, "link", "set", port, "master", "br0")
            ip("-n", bridge, "link", "set", port, "up")
            ip("-n", namespace, "link", "set", "lo", "up")
            ip("-n", namespace, "addr", "add", f"{net.address[name]}/24", "dev", "eth0")
            ip("-n", namespace, "link", "set", "eth0", "multicast", "on")
            ip("-n", namespace, "link", "set", "eth0", "up")
            ip("-n", namespace, "route", "add", "224.0.0.0/4", "dev", "eth0")
        yield net
    finally:
        for namespace in reversed(made):
            subprocess.run(["ip", "netns", "del", namespace], capture_output=True, check=False)
