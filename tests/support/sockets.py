"""Which TCP addresses a process tree listens on, read from /proc (Linux): what `ss -ltnp`
shows, without a subprocess."""

from __future__ import annotations

import ipaddress
import os
from pathlib import Path

PROC = Path("/proc")
LISTEN = "0A"  # the TCP state of a listening socket in /proc/net/tcp{,6}
LOOPBACK = {"127.0.0.1", "::1", "::ffff:127.0.0.1"}


def address(hex_address: str) -> tuple[str, int]:
    """'0100007F:2694' (/proc/net/tcp, little-endian words) -> ('127.0.0.1', 9876)."""
    host, port = hex_address.split(":")
    raw = bytes.fromhex(host)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    ip = ipaddress.ip_address(words)
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        return f"::ffff:{ip.ipv4_mapped}", int(port, 16)  # as ss shows it
    return str(ip), int(port, 16)


def listening() -> dict[int, tuple[str, int]]:
    """Every listening TCP socket of this machine: inode -> (address, port)."""
    sockets = {}
    for table in ("tcp", "tcp6"):
        path = PROC / "net" / table
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == LISTEN:
                sockets[int(fields[9])] = address(fields[1])
    return sockets


def listeners_on(port: int) -> set[str]:
    """The addresses something listens on at `port`."""
    return {host for host, p in listening().values() if p == port}


def owners(port: int) -> set[int]:
    """The processes (of this user) listening on `port`."""
    inodes = {inode for inode, (_, p) in listening().items() if p == port}
    pids = (int(path.name) for path in PROC.glob("[0-9]*"))
    return {pid for pid in pids if socket_inodes(pid) & inodes}


def socket_inodes(pid: int) -> set[int]:
    """The inodes of the sockets process `pid` holds (none if it is gone or not ours)."""
    try:
        fds = list((PROC / str(pid) / "fd").iterdir())
    except OSError:
        return set()
    inodes = set()
    for fd in fds:
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(int(link[len("socket:[") : -1]))
    return inodes


def tree(root: int) -> set[int]:
    """`root` and every process below it."""
    parents = {}
    for stat in PROC.glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    below, grew = {root}, True
    while grew:
        more = {pid for pid, parent in parents.items() if parent in below} - below
        below |= more
        grew = bool(more)
    return below


def tree_listeners(root: int) -> set[tuple[str, int]]:
    """The (address, port) pairs the processes of `root`'s tree listen on."""
    sockets = listening()
    inodes = set().union(*(socket_inodes(pid) for pid in tree(root)))
    return {sockets[inode] for inode in inodes if inode in sockets}
