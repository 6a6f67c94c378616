"""``--scheduler ADDRESS``: a running Dask scheduler, checked before a command creates anything.

The address is read first (a scheme Dask speaks over TCP, a host, a port in 1..65535: anything
else is a usage error, exit 2), then the scheduler is knocked on with a plain TCP connection
that gives up after ``CONNECT_TIMEOUT_S``: nothing listening there is a clear error at once
(exit 1), instead of Dask's 30 s of retries and a traceback, and no output folder is made.
"""

from __future__ import annotations

import re
import socket
from dataclasses import dataclass

from mocapfill_gui.cli.usage import UsageError
from mocapfill_gui.core.errors import MocapfillError

SCHEMES = ("tcp", "tls", "ws", "wss")  # Dask's transports over TCP
CONNECT_TIMEOUT_S = 5.0
_ADDRESS = re.compile(
    r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[^\]]*\]|[^:/\[\]]*)(?::(?P<port>[^/]*))?$"
)


@dataclass(frozen=True)
class Address:
    scheme: str
    host: str  # without the brackets of an IPv6 address
    port: int

    def __str__(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.scheme}://{host}:{self.port}"


def parse_address(text: str) -> Address:
    """``tcp://host:8786``, ``host:8786`` (tcp), ``tls://[::1]:8786``; a ``UsageError`` saying what is wrong."""
    m = _ADDRESS.match(text.strip())
    example = "give it as tcp://HOST:PORT, e.g. tcp://localhost:8786"
    if m is None:
        raise UsageError(f"--scheduler {text}: not a scheduler address; {example}")
    scheme = (m.group("scheme") or "tcp").lower()
    if scheme not in SCHEMES:
        raise UsageError(f"--scheduler {text}: unknown scheme {scheme!r} (Dask speaks {', '.join(SCHEMES)}); {example}")
    host = (m.group("host") or "").strip("[]")
    if not host:
        raise UsageError(f"--scheduler {text}: no host; {example}")
    port_text = m.group("port")
    if port_text is None or port_text == "":
        raise UsageError(f"--scheduler {text}: no port; {example}")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise UsageError(f"--scheduler {text}: port {port_text} is not a port number (1 to 65535)")
    return Address(scheme, host, int(port_text))


def check_reachable(address: Address, given: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """A ``MocapfillError`` naming the address unless something accepts a connection there."""
    try:
        with socket.create_connection((address.host, address.port), timeout=timeout):
            pass
    except socket.gaierror as e:
        why = e.strerror or str(e)
        raise MocapfillError(given, f"no Dask scheduler answers there: the host is unknown ({why})") from None
    except TimeoutError:
        raise MocapfillError(given, f"no Dask scheduler answers there within {timeout:g} s; is it running, and is "
                                    "the address right?") from None  # fmt: skip
    except OSError as e:
        raise MocapfillError(given, f"no Dask scheduler answers there ({(e.strerror or str(e)).lower()}); start one "
                                    "('dask scheduler') or check the address") from None  # fmt: skip
