"""Serving the studio: a Panel (Bokeh server) app on one scenario, stopped cleanly by Ctrl-C or SIGTERM.

What is protected: off loopback every request needs the server's token (in the URL printed, as Jupyter does, or
``--token``; then a cookie), else 403; only pages of the server's own names and addresses on its port may open
the live connection; session ids are signed with a secret made for this run, so a forged one is refused; a
page's computation runs off the event loop within a budget, so no page can freeze the others. What is not: the
connection is plain HTTP (put a TLS proxy in front to share it beyond a trusted network), and everyone holding
the token may use the page (there are no accounts).
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
import signal
import socket
import sys
import threading
from collections.abc import Callable, Mapping

from ..limits import TOML_BYTES
from .jobs import DEFAULT_BUDGET, cancel_all
from .session import Session

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5006
TOKEN_COOKIE = "robustarm_studio_token"
WEBSOCKET_BYTES = 4 * TOML_BYTES
"""The live connection's largest message: an upload of TOML_BYTES (base64, in a JSON message) fits, so an
oversize file gets its message on the page rather than a closed connection."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` is an address only this machine reaches."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _names(*names: str) -> list[str]:
    """``names`` and the addresses they resolve to."""
    found = {n for n in names if n}
    for name in list(found):
        try:
            found.update(info[4][0] for info in socket.getaddrinfo(name, None))
        except OSError:
            pass
    return sorted(found)


def allowed_origins(host: str, port: int) -> list[str]:
    """The pages whose scripts may connect: this machine's for the default address; for a wildcard address
    every name and address of this machine; for another host, its name and addresses; never every origin."""
    if is_loopback(host):
        return [f"127.0.0.1:{port}", f"localhost:{port}"]
    names = _names(socket.gethostname(), socket.getfqdn(), "localhost", "127.0.0.1") \
        if host in ("0.0.0.0", "::", "") else _names(host)
    return [f"[{n}]:{port}" if ":" in n else f"{n}:{port}" for n in names]


def _token_auth(token: str):
    """A Bokeh auth provider: the request's ``token`` argument or cookie must be ``token``, else 403."""
    from bokeh.server.auth_provider import AuthProvider
    from tornado.web import HTTPError

    def user(handler):
        given = handler.get_argument("token", default=None) or handler.get_cookie(TOKEN_COOKIE) or ""
        if not hmac.compare_digest(given.encode(), token.encode()):
            return None
        if handler.get_cookie(TOKEN_COOKIE) != token:   # the page's own requests and its connection carry it
            handler.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="Strict")
        return "studio"

    def refuse(handler):
        raise HTTPError(403, "this studio needs its token: open the URL robustarm studio printed")

    class TokenAuth(AuthProvider):
        get_user = property(lambda self: user)
        get_login_url = property(lambda self: refuse)

    return TokenAuth()


def free_port(host: str) -> int:
    """A port the system has free on ``host`` now (``--port 0``), so the allowed origins can name it."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def serve_studio(data: Mapping, source: str, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 open_browser: bool = True, announce: Callable[[str], None] = print,
                 budget: float = DEFAULT_BUDGET, token: str | None = None) -> int:
    """Serve the studio on ``data`` (a parsed scenario) until interrupted; returns 0.

    The page works on this scenario and on files uploaded to it; it reads no path typed into it. ``host`` is
    the address bound (127.0.0.1 unless given); ``port`` 0 picks a free one. The URL is announced once the
    server listens. Each page's computation stops after ``budget`` seconds. Off loopback every request needs
    ``token`` (a random one when None, in the URL announced); on loopback only if one is given.

    Raises
    ------
    ScenarioError
        When the scenario cannot be designed and run (before anything is served).
    """
    import panel as pn

    from .page import studio_page

    base = Session(data, source)   # a bad scenario fails here, before a server starts; each page copies it
    # The event loop waits for the interpreter lock while a page's computation holds it: at most this long
    # each time (Python's default, 5 ms, made a page load several times slower beside one).
    sys.setswitchinterval(0.0005)
    port = port or free_port(host)
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(24)
    options = {} if token is None else {"auth_provider": _token_auth(token)}
    server = pn.serve({"studio": lambda: studio_page(base.copy(), budget)}, address=host, port=port,
                      show=False, start=False, title="robustarm studio", threaded=False, verbose=False,
                      websocket_origin=allowed_origins(host, port), sign_sessions=True,
                      secret_key=secrets.token_urlsafe(32), generate_session_ids=True,
                      websocket_max_message_size=WEBSOCKET_BYTES, **options)
    server.start()
    shown = host if host not in ("0.0.0.0", "::", "") else "127.0.0.1"
    shown = f"[{shown}]" if ":" in shown else shown
    url = f"http://{shown}:{server.port}/studio" + ("" if token is None else f"?token={token}")
    announce(f"robustarm studio: serving {source} at {url} (Ctrl-C to stop)")
    if open_browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    loop = server.io_loop
    events = loop.asyncio_loop
    on_main = threading.current_thread() is threading.main_thread()
    if on_main:   # SIGTERM stops the loop; Ctrl-C raises KeyboardInterrupt out of it
        events.add_signal_handler(signal.SIGTERM, loop.stop)
    try:
        loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        cancel_all()   # the computations stop at their next progress point; their threads are daemons
        if on_main:
            events.remove_signal_handler(signal.SIGTERM)
        server.stop()
    announce("robustarm studio: stopped")
    return 0
