# Copyright 2026 crimp_twin contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Keep DDS on this host: the environment every process that starts rclpy gets here."""

import os

# Fast DDS (the rmw of requirements-ros.txt) puts domain d on the UDP ports
# PB + DG * d + offset, PB = 7400 and DG = 250 (the RTPS specification's defaults): every
# participant of the domain binds one or more ports in [7400 + 250 d, 7400 + 250 (d + 1)).
PORT_BASE = 7400
DOMAIN_GAIN = 250
# Ids 1 to 101: the ports of domain 101 end just below 33000, clear of Linux's ephemeral
# range (from 32768 on, with the participant ports well below it); 0 is everyone's default.
DOMAIN_IDS = range(1, 102)


def bound_udp_ports():
    """Return the set of UDP ports bound on this host (IPv4 and IPv6), from /proc."""
    ports = set()
    for table in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            with open(table, encoding='ascii') as fh:
                next(fh, None)
                for line in fh:
                    fields = line.split()
                    if len(fields) > 1 and ':' in fields[1]:
                        ports.add(int(fields[1].rsplit(':', 1)[1], 16))
        except (OSError, ValueError):
            continue
    return ports


def domain_in_use(domain_id, ports=None):
    """Return True when a DDS participant of ``domain_id`` has a port bound on this host."""
    ports = bound_udp_ports() if ports is None else ports
    low = PORT_BASE + DOMAIN_GAIN * int(domain_id)
    return any(low <= port < low + DOMAIN_GAIN for port in ports)


def free_domain_id(start=None):
    """
    Return a ROS domain id in DOMAIN_IDS with no participant on this host.

    The search begins at id ``start`` (wrapped into the range; default: one derived from
    the process id, so that two sessions starting together try different ids first) and
    goes up; when every id is taken (or /proc is unreadable, which finds all free) the
    first one tried is returned.
    """
    ids = list(DOMAIN_IDS)
    first = ((os.getpid() if start is None else int(start)) - ids[0]) % len(ids)
    order = ids[first:] + ids[:first]
    ports = bound_udp_ports()
    for domain in order:
        if not domain_in_use(domain, ports):
            return domain
    return order[0]


def worker_domain_id(index, count, base=None):
    """
    Return the ROS domain id of worker ``index`` of the ``count`` processes of one session.

    Worker i tries ``base + i`` first (``base``: the caller's ROS_DOMAIN_ID; without one, an
    id derived from the parent process id, which the workers share), then the ids of
    DOMAIN_IDS equal to it modulo ``count``, upwards and wrapping around; it takes the first
    with no participant on this host (when all are taken, the first tried).  Each worker
    searches its own residue class, so no two workers of the session take the same id, even
    before any of them has started a participant.  ``base + i`` outside DOMAIN_IDS is tried
    only as the caller's own id (worker 0).
    """
    ids = list(DOMAIN_IDS)
    given = base is not None
    if not given:
        base = ids[0] + (os.getppid() - ids[0]) % len(ids)
    first = int(base) + int(index)
    mine = [d for d in ids if (d - first) % count == 0]
    order = [d for d in mine if d > first] + [d for d in mine if d < first]
    if first in DOMAIN_IDS or (given and index == 0):
        order.insert(0, first)
    ports = bound_udp_ports()
    for domain in order:
        if not domain_in_use(domain, ports):
            return domain
    return order[0]


def pin_to_localhost(domain_id=None, *, start=None):
    """
    Set localhost-only discovery and a ROS domain in os.environ; return a copy of it.

    The domain is ``domain_id`` if given, else the caller's ROS_DOMAIN_ID, else a free
    one (``free_domain_id(start)``: no participant of it on this host).
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    elif not os.environ.get('ROS_DOMAIN_ID', '').strip():
        os.environ['ROS_DOMAIN_ID'] = str(free_domain_id(start))
    return dict(os.environ)


def pin_worker_to_localhost(index, count):
    """
    Pin worker ``index`` of ``count`` (pytest-xdist) to localhost and a domain of its own.

    ``worker_domain_id`` of the caller's ROS_DOMAIN_ID (else of the parent's pid): the
    workers of one session run their DDS tests side by side and never meet.
    """
    given = os.environ.get('ROS_DOMAIN_ID', '').strip()
    base = int(given) if given.isdigit() else None
    return pin_to_localhost(worker_domain_id(index, max(1, int(count)), base))
