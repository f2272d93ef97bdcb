"""`geardyn view` owns what it starts, with a real `rerun`: the server and the viewer run in
process groups of their own and none of their processes is left after geardyn ends (a signal,
a viewer that fails, a port in use); everything listens on 127.0.0.1 by default; a native
viewer without a display is refused with a pointer to --web."""
import os
import signal
import socket
import subprocess
import time

import pytest

from rerun_util import free_port, rerun_cli, wait_for_port

# geardyn stops each group with SIGTERM, then SIGKILL after 5 s (STOP_GRACE in src/cli/view.rs);
# a minute means it did not.
EXIT_LIMIT_S = 60.0

CAMPAIGN = """
[campaign]
name = "viewed"
base = "{base}"

[set]
"solver.discard_cycles" = 20
"solver.record_cycles" = 4

[[axis]]
name = "torque"
keys = ["operating.input_torque_Nm"]
values = [150.0, 200.0]

[output]
formats = ["rrd"]
"""


@pytest.fixture(scope="module")
def campaign(geardyn, root, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("view")
    (tmp / "c.toml").write_text(CAMPAIGN.format(base=root / "runs/examples/spur_pair.toml"))
    out = tmp / "out"
    geardyn("campaign", "run", tmp / "c.toml", "--out", out, "--quiet")
    return out


def env(**extra):
    """The venv's `rerun` first on PATH; `None` values unset."""
    e = dict(os.environ, RERUN_ANALYTICS="0")
    e["PATH"] = os.path.dirname(rerun_cli()) + os.pathsep + e.get("PATH", "")
    for k, v in extra.items():
        if v is None:
            e.pop(k, None)
        else:
            e[k] = v
    return e


def processes_naming(marker):
    """Pids of every process whose command line contains `marker` (a port number given only to
    this test's server)."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmd and "rerun" in cmd:
            found.append((int(pid), cmd))
    return found


def listening(port):
    """The local addresses listening on TCP `port` (from /proc/net/tcp and tcp6)."""
    addrs = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                host, p = local.rsplit(":", 1)
                if state == "0A" and int(p, 16) == port:  # 0A: LISTEN
                    addrs.append(host)
    return addrs


def start_view(geardyn, *args, **extra):
    return subprocess.Popen([geardyn.exe, "view", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env(**extra))


def assert_nothing_left(marker):
    """No process started for `marker` is left. geardyn has exited and reaped its leaders, so
    what remains would be an orphan; the kernel may take a moment to end SIGKILLed ones."""
    deadline = time.monotonic() + 10
    while processes_naming(marker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert processes_naming(marker) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_stops_the_server_and_leaves_no_process(geardyn, campaign, sig):
    port = free_port()
    p = start_view(geardyn, campaign, "--no-viewer", "--port", port)
    wait_for_port(port, p)
    assert listening(port) == ["0100007F"], listening(port)  # 127.0.0.1 only
    assert processes_naming(str(port)), "the server runs"
    p.send_signal(sig)
    p.wait(EXIT_LIMIT_S)
    assert p.returncode == 128 + sig, p.stderr.read()
    assert_nothing_left(str(port))


def test_a_port_in_use_is_an_error_naming_it(geardyn, campaign):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        p = start_view(geardyn, campaign, "--no-viewer", "--port", port)
        out, err = p.communicate(timeout=EXIT_LIMIT_S)
    assert p.returncode == 2, err
    assert f"port {port} is taken" in err and "--port" in err, err
    assert "serving" not in out
    assert_nothing_left(str(port))


def test_a_viewer_that_fails_takes_its_server_with_it(geardyn, campaign):
    port = free_port()
    # A display that does not exist: the native viewer starts and fails (winit).
    p = start_view(geardyn, campaign, "--port", port, DISPLAY=":97", WAYLAND_DISPLAY=None)
    out, err = p.communicate(timeout=EXIT_LIMIT_S)
    assert p.returncode == 2, err
    assert "the viewer exited" in err, err
    assert_nothing_left(str(port))


def test_no_display_is_refused_with_a_pointer_to_the_web_viewer(geardyn, campaign):
    port = free_port()
    p = start_view(geardyn, campaign, "--port", port, DISPLAY=None, WAYLAND_DISPLAY=None)
    out, err = p.communicate(timeout=EXIT_LIMIT_S)
    assert p.returncode == 2, err
    assert "no display" in err and "--web" in err, err
    assert_nothing_left(str(port))


def test_the_web_viewer_listens_on_localhost_and_stops(geardyn, campaign):
    port, web = free_port(), free_port()
    p = start_view(geardyn, campaign, "--web", "--port", port, "--web-port", web)
    wait_for_port(web, p)
    assert listening(port) == ["0100007F"] and listening(web) == ["0100007F"]
    p.send_signal(signal.SIGTERM)
    p.wait(EXIT_LIMIT_S)
    assert p.returncode == 128 + signal.SIGTERM
    assert_nothing_left(str(web))
    assert_nothing_left(str(port))
