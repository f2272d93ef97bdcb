"""Helpers for the Rerun checks: a free port, the venv's `rerun`, a process group that is
stopped on exit, and waiting for a catalog server to answer."""
import contextlib
import os
import signal
import socket
import subprocess
import sys
import time

# A server on an idle 2-core machine answers within a few seconds; a minute means it is hung.
SERVER_START_LIMIT_S = 60.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rerun_cli():
    return os.path.join(os.path.dirname(sys.executable), "rerun")


@contextlib.contextmanager
def process_group(args, **kw):
    """Start `args` in its own session, so that it and every child (the `rerun` wrapper starts
    the real binary) are stopped together."""
    p = subprocess.Popen(args, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, **kw)
    try:
        yield p
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(p.pid, sig)
                p.wait(10)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue


def wait_for_catalog(url, proc):
    import rerun as rr

    deadline = time.monotonic() + SERVER_START_LIMIT_S
    while True:
        if proc.poll() is not None:
            raise AssertionError(f"server exited ({proc.returncode}): {proc.stdout.read()}")
        try:
            client = rr.catalog.CatalogClient(url)
            client.datasets()
            return client
        except Exception:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


def wait_for_port(port, proc):
    """Until something accepts TCP connections on 127.0.0.1:`port` (the viewer listens), at
    most SERVER_START_LIMIT_S; fails at once if `proc` exits."""
    deadline = time.monotonic() + SERVER_START_LIMIT_S
    while True:
        if proc.poll() is not None:
            raise AssertionError(f"exited ({proc.returncode}): {proc.stdout.read()}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def wait_until_stable(path, min_bytes, limit_s):
    """Until `path` holds at least `min_bytes` and stops growing between two looks, at most
    `limit_s`: a receiver has written what it was sent."""
    deadline = time.monotonic() + limit_s
    last = -1
    while time.monotonic() < deadline:
        size = path.stat().st_size if path.exists() else 0
        if size >= min_bytes and size == last:
            return
        last = size
        time.sleep(0.5)
    raise AssertionError(f"{path}: {last} bytes after {limit_s} s")
