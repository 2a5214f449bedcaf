"""Test helpers: real pymavlink frames without sockets (pack with an identity, parse back)."""

from companion.link.connection import mavlink  # noqa: F401  (forces MAVLink 2 before the dialect loads)


class Capture:
    """A file-like sink for a pymavlink MAVLink object; ``messages()`` parses what was written."""

    def __init__(self):
        self.data = bytearray()

    def write(self, buf):
        self.data += buf

    def messages(self):
        parser = mavlink.MAVLink(None)
        out = parser.parse_buffer(bytes(self.data)) or []
        self.data.clear()
        return out


def identity(sysid: int, compid: int, sink=None):
    return mavlink.MAVLink(sink if sink is not None else Capture(), srcSystem=sysid, srcComponent=compid)


def from_source(msg, sysid: int = 1, compid: int = 1):
    """``msg`` as received from (sysid, compid): packed and parsed back, so get_srcSystem() etc. work."""
    mav = identity(sysid, compid)
    buf = msg.pack(mav)
    return mavlink.MAVLink(None).parse_char(buf)
