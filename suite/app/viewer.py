"""Commands that open or serve a run's recording: the native Rerun viewer, or Rerun's web viewer
served over HTTP for a machine without a display (`bodyschema view ID --web`).

The web viewer is the `rerun` executable of the installed rerun-sdk run as
`rerun --serve-web --web-viewer-port W --port G recording.rrd`: it loads the file into its gRPC
proxy (port G) and hosts the viewer's HTML and Wasm (port W); a browser that opens
`http://HOST:W/?url=rerun+http://HOST:G/proxy` shows the recording. It serves until interrupted.
Both ports are bound to 127.0.0.1 unless `--host` says otherwise (`--bind`), and are checked free
before the URL is printed, so a second viewer never prints a URL that shows the first one's
recording.
"""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from urllib.parse import quote

WEB_PORT = 9090     # Rerun's own default for the web viewer
GRPC_PORT = 9876    # Rerun's own default for its gRPC proxy


def rerun_executable() -> str:
    """The `rerun` of this environment (beside the interpreter), else the one on PATH."""
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else (shutil.which("rerun") or str(beside))


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def native_command(rrd) -> list[str]:
    return [rerun_executable(), str(rrd)]


HOST = "127.0.0.1"


def web_command(rrd, web_port: int = WEB_PORT, grpc_port: int = GRPC_PORT,
                host: str = HOST) -> list[str]:
    return [rerun_executable(), "--serve-web", "--bind", host, "--web-viewer-port",
            str(int(web_port)), "--port", str(int(grpc_port)), str(rrd)]


def port_free(host: str, port: int) -> bool:
    """Whether a server could listen on host:port now."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, int(port)))
        except OSError:
            return False
    return True


def free_port(host: str = HOST) -> int:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def check_ports(host: str, web_port: int, grpc_port: int) -> None:
    """Refuse (ValueError naming the port and a free one) a port another server holds."""
    if int(web_port) == int(grpc_port):
        raise ValueError(f"--port {web_port} and --grpc-port {grpc_port} must differ")
    for flag, port in (("--port", web_port), ("--grpc-port", grpc_port)):
        if not 0 < int(port) < 65536:
            raise ValueError(f"{flag} {port} is not a port (1-65535)")
        if not port_free(host, port):
            raise ValueError(f"port {port} on {host} is in use (another viewer?); pick a free one, "
                             f"e.g. {flag} {free_port(host)}")


def web_url(web_port: int = WEB_PORT, grpc_port: int = GRPC_PORT, host: str = "127.0.0.1") -> str:
    """The address of the served recording in a browser."""
    proxy = f"rerun+http://{host}:{int(grpc_port)}/proxy"
    return f"http://{host}:{int(web_port)}/?url={quote(proxy, safe='')}"


def open_native(rrd, print_only: bool = False) -> int:
    """Open the recording in the native viewer; without a display (or with print_only) print
    the command instead."""
    command = native_command(rrd)
    if print_only or not has_display():
        print(" ".join(command))
        return 0
    return subprocess.call(command)


def serve_web(rrd, web_port: int = WEB_PORT, grpc_port: int = GRPC_PORT,
              print_only: bool = False, host: str = HOST) -> int:
    """Serve the recording in Rerun's web viewer: checks both ports free, prints the URL to open
    (no display needed), then serves until interrupted (Ctrl-C ends it with status 0)."""
    rrd = Path(rrd)
    if not rrd.is_file():
        raise FileNotFoundError(f"no recording {rrd}")
    check_ports(host, web_port, grpc_port)
    command = web_command(rrd, web_port, grpc_port, host)
    shown = socket.gethostname() if host in ("0.0.0.0", "::") else host
    print(f"Rerun web viewer for {rrd}: {web_url(web_port, grpc_port, shown)}", flush=True)
    if print_only:
        print(" ".join(command))
        return 0
    try:
        return subprocess.call(command)
    except KeyboardInterrupt:
        return 0
