"""A ROS 2 peer built on Eclipse Cyclone DDS alone: topics and rmw_cyclonedds-style service
clients (rq/<name>Request, rr/<name>Reply, request header in the payload)."""
import os
import random
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

LATCHED = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal,
              Policy.History.KeepLast(1))
DEFAULT = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
              Policy.History.KeepLast(10))
# rmw_cyclonedds services: reliable, volatile, keep last 10 (rmw_qos_profile_services_default)
SERVICES = DEFAULT


def participant():
    return DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))


def subscribe(dp, name, typ, qos=DEFAULT):
    return DataReader(dp, Topic(dp, "rt" + name, typ), qos=qos)


def publish(dp, name, typ, qos=DEFAULT):
    return DataWriter(dp, Topic(dp, "rt" + name, typ), qos=qos)


class ServiceClient:
    """Calls a service as rmw_cyclonedds_cpp does; retries while the first requests may be
    lost right after discovery."""

    def __init__(self, dp, name, req_type, resp_type):
        self.guid = random.getrandbits(63)
        self.seq = 0
        self.writer = DataWriter(dp, Topic(dp, f"rq{name}Request", req_type), qos=SERVICES)
        self.reader = DataReader(dp, Topic(dp, f"rr{name}Reply", resp_type), qos=SERVICES)

    def call(self, request, timeout_s=10.0, retry_s=1.0):
        """Sends `request` until a reply arrives, resending every `retry_s` (the first request
        after discovery can be lost); a reply to any of this call's sends counts, so a server
        slower than `retry_s` is not chased forever. Returns (reply, seconds from the answered
        send to its reply)."""
        deadline = time.monotonic() + timeout_s
        sent = {}
        while time.monotonic() < deadline:
            self.seq += 1
            request.client_guid = self.guid
            request.sequence_number = self.seq
            sent[self.seq] = time.monotonic()
            self.writer.write(request)
            try_deadline = min(deadline, sent[self.seq] + retry_s)
            while time.monotonic() < try_deadline:
                for reply in self.reader.take(N=16):
                    if reply.client_guid == self.guid and reply.sequence_number in sent:
                        return reply, time.monotonic() - sent[reply.sequence_number]
                time.sleep(0.0005)
        raise TimeoutError("no reply")


def take_one(reader, timeout_s):
    """The first sample within `timeout_s`, or None."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        samples = reader.take(N=1)
        if samples:
            return samples[0]
        time.sleep(0.001)
    return None
