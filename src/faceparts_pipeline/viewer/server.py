"""Start the viewer: check the port, open the project's catalog, serve the page until interrupted."""

from __future__ import annotations

import errno
import logging
import socket
from pathlib import Path

import viser

from faceparts_pipeline.viewer.app import ViewerApp
from faceparts_pipeline.viewer.catalog import ProjectCatalog, ViewerError

log = logging.getLogger(__name__)


LABEL = "faceparts-pipeline viewer"  # the GUI panel title: sent over the websocket (browser.open_viewer waits for it)


def check_port(host: str, port: int) -> None:
    """Fail with a clear message when ``host:port`` cannot be bound (viser itself would silently take the next port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        try:
            sock.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise ViewerError(
                    f"port {port} on {host} is in use (another viewer or server?): pass a free one, e.g. --port {port + 1}"
                ) from exc
            raise ViewerError(f"cannot listen on {host}:{port}: {exc.strerror}") from exc


def start(
    project_path: str | Path, host: str = "127.0.0.1", port: int = 8080, env: str | None = None, avatar: str | None = None
) -> tuple[viser.ViserServer, ViewerApp]:
    """A running viewer server on the project at ``project_path`` (stop it with ``server.stop()``)."""
    check_port(host, port)
    catalog = ProjectCatalog(project_path, env)
    if avatar is not None:
        catalog.check_avatar(avatar)  # before the server starts: a typo fails at once
    server = viser.ViserServer(host=host, port=port, label=LABEL, verbose=False)
    try:
        app = ViewerApp(server, catalog, avatar)
    except BaseException:
        server.stop()
        raise
    return server, app
