"""The explorer's web server: a small JSON API and the page, on Starlette, served by uvicorn.

Starlette (routing, static files, trusted hosts), uvicorn (the ASGI server) and threadpoolctl
(one BLAS thread per request) are the ``[explore]`` extra; the page draws its charts with
plotly.js, the copy that the ``plotly`` Python package ships (``plotly/package_data/plotly.min.js``),
served from this machine: the page needs no network.

API (every request and answer a JSON object; errors ``{"error": "<field> = <value> is invalid:
<allowed>"}`` with status 400, or 500 for a fault of the explorer, and the server keeps serving):

=======================  ===========================================  ==========================
route                    request                                      answer
=======================  ===========================================  ==========================
``GET /api/catalogue``   -                                            gaits, designs, limits
``POST /api/gait``       ``gait``                                     :meth:`Explorer.gait_view`
``POST /api/evaluate``   ``gait``, ``design``, optional ``drag``      :meth:`Explorer.evaluate`
``POST /api/landscape``  ``gait``, optional ``stiffness_N_per_m``     :meth:`Explorer.landscape`
``POST /api/load``       ``design`` (an id), ``gait``                 ``{"design": ...}``
``POST /api/save``       ``gait``, ``design``, ``name``,              :meth:`Explorer.save`
                         ``overwrite``
=======================  ===========================================  ==========================

Gaits and designs are named by the catalogue's ids, never by path. POST requests must say
``Content-Type: application/json``, which a page of another site cannot send without the
browser asking first (and this server never agrees), and the ``Host`` header must be this
server's own address, so that a web page elsewhere cannot drive a local explorer.
"""

from __future__ import annotations

import ipaddress
import json
import socket
import sys
import threading
import traceback
import webbrowser
from dataclasses import dataclass
from pathlib import Path

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from ...errors import InputError
from .explorer import Explorer

STATIC = Path(__file__).with_name("static")
#: Largest request body accepted, bytes (a design is a few hundred).
MAX_BODY_BYTES = 64 * 1024


def plotly_js() -> Path:
    """The plotly.js bundle shipped inside the ``plotly`` Python package."""
    import plotly  # optional heavy dependency (the [explore] extra), only for the file it ships

    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise InputError("plotly", plotly.__version__, "a plotly package that ships package_data/plotly.min.js")
    return path


class _Json(JSONResponse):
    """JSON without NaN (the explorer turns NaN into null) and without spaces."""

    def render(self, content) -> bytes:
        return json.dumps(content, allow_nan=False, separators=(",", ":")).encode("utf-8")


def _error(message: str, status: int) -> _Json:
    return _Json({"error": " ".join(message.split())}, status_code=status)


async def _payload(request: Request) -> dict:
    if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
        raise InputError("Content-Type", request.headers.get("content-type"), "application/json")
    body = await request.body()
    if len(body) > MAX_BODY_BYTES:
        raise InputError("request body", f"{len(body)} bytes", f"at most {MAX_BODY_BYTES} bytes")
    try:
        payload = json.loads(body)
    except (ValueError, UnicodeDecodeError):
        raise InputError("request body", body[:40].decode("utf-8", "replace"), "a JSON object") from None
    if not isinstance(payload, dict):
        raise InputError("request body", type(payload).__name__, "a JSON object")
    return payload


def _endpoint(compute):
    """An endpoint running ``compute(payload)`` in a worker thread, errors as JSON messages."""

    async def endpoint(request: Request) -> Response:
        try:
            payload = await _payload(request) if request.method == "POST" else {}
            return _Json(await run_in_threadpool(compute, payload))
        except InputError as exc:
            return _error(str(exc), 400)
        except Exception as exc:  # a fault of the explorer: reported, and the server keeps serving
            traceback.print_exc(file=sys.stderr)
            return _error(f"internal error ({type(exc).__name__}: {exc}); the server keeps running", 500)

    return endpoint


def create_app(explorer: Explorer, allowed_hosts=("127.0.0.1", "localhost", "[::1]", "::1")) -> Starlette:
    """The Starlette application of an :class:`Explorer` (routes in the module docstring).

    Parameters
    ----------
    explorer : Explorer
    allowed_hosts : sequence of str
        Accepted ``Host`` header names (``"*"`` for any).
    """
    def known(payload: dict, key: str):
        if key not in payload:
            raise InputError("request", sorted(payload), f"a JSON object with {key!r}")
        return payload[key]

    routes = [
        Route("/", lambda request: FileResponse(STATIC / "index.html")),
        Route("/vendor/plotly.min.js", lambda request: FileResponse(plotly_js(), media_type="text/javascript")),
        Route("/api/catalogue", _endpoint(lambda payload: explorer.catalogue_view())),
        Route("/api/gait", _endpoint(lambda p: explorer.gait_view(known(p, "gait"))), methods=["POST"]),
        Route("/api/evaluate", _endpoint(lambda p: explorer.evaluate(known(p, "gait"), known(p, "design"),
                                                                     p.get("drag"))), methods=["POST"]),
        Route("/api/landscape", _endpoint(lambda p: explorer.landscape(known(p, "gait"),
                                                                       p.get("stiffness_N_per_m"))),
              methods=["POST"]),
        Route("/api/load", _endpoint(lambda p: {"design": explorer.load_design(known(p, "design"),
                                                                               known(p, "gait")).as_json()}),
              methods=["POST"]),
        Route("/api/save", _endpoint(lambda p: explorer.save(known(p, "gait"), known(p, "design"), known(p, "name"),
                                                             p.get("overwrite", False))), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC)),
    ]

    async def not_found(request: Request, exc) -> Response:
        return _error(f"{request.url.path} = not found: one of the page's routes", getattr(exc, "status_code", 404))

    return Starlette(routes=routes, middleware=[Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))],
                     exception_handlers={404: not_found, 405: not_found})


def is_loopback(host: str) -> bool:
    """Whether every address ``host`` names is a loopback address (127.0.0.0/8, ::1)."""
    try:
        addresses = {info[4][0] for info in socket.getaddrinfo(host, None)}
    except socket.gaierror:
        raise InputError("--host", host, "an address or a name of this machine") from None
    return all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses)


@dataclass
class Listening:
    """A bound, listening socket and what the server needs to know about it.

    Attributes
    ----------
    sock : socket.socket
    url : str
        The page's address, ``http://HOST:PORT/``.
    allowed_hosts : tuple of str
        ``Host`` header names accepted (``"*"`` for a non-loopback address).
    """

    sock: socket.socket
    url: str
    allowed_hosts: tuple


def listen(host: str = "127.0.0.1", port: int = 0, warn=print) -> Listening:
    """Bind ``host:port`` (port 0: a free one) and listen; a warning goes to ``warn`` unless the host is
    a loopback address. Done before the folders are read, so that a port in use fails at once."""
    loopback = is_loopback(host)
    if not loopback:
        warn(f"warning: --host {host} is not a loopback address: anyone who can reach this machine can see the "
             "folders named here and save designs into the designs folder")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # proto named: asyncio sets TCP_NODELAY only on sockets whose proto is IPPROTO_TCP (an accepted
    # socket inherits the listening one's), and without it a response's last segment waited for the
    # client's delayed ACK, ~40 ms per update on a keep-alive connection (measured 2026-12-23)
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host.strip("[]"), port))
        sock.listen(128)
    except OSError:
        sock.close()
        raise
    shown = f"[{host.strip('[]')}]" if ":" in host else host
    url = f"http://{shown}:{sock.getsockname()[1]}/"
    hosts = ("127.0.0.1", "localhost", "[::1]", "::1", host, shown) if loopback else ("*",)
    return Listening(sock, url, hosts)


def serve(explorer: Explorer, listening: Listening, open_browser: bool = True, say=print) -> None:
    """Serve the explorer on a :func:`listen` socket until Ctrl-C: print the address, open the browser,
    run uvicorn.

    Parameters
    ----------
    explorer : Explorer
    listening : Listening
    open_browser : bool
    say : callable
        Where the address is written.
    """
    import uvicorn  # optional heavy dependencies (the [explore] extra)
    from threadpoolctl import threadpool_limits

    # One BLAS thread: the requests already run side by side, and BLAS threads competing with them
    # and with other processes made a resolution-10 landscape take 15.2 s instead of 2.3 s (2 cores
    # under load, 2026-12-23)
    threadpool_limits(1, user_api="blas")
    server = uvicorn.Server(uvicorn.Config(create_app(explorer, listening.allowed_hosts), log_level="warning",
                                           access_log=False, lifespan="off"))
    say(f"walkassist explore: {listening.url} (Ctrl-C to stop)")
    if open_browser:
        threading.Thread(target=webbrowser.open, args=(listening.url,), daemon=True).start()
    try:
        server.run(sockets=[listening.sock])
    finally:
        listening.sock.close()


__all__ = ["Listening", "MAX_BODY_BYTES", "create_app", "is_loopback", "listen", "plotly_js", "serve"]
