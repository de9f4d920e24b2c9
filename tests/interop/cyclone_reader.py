"""A second DDS vendor: Eclipse Cyclone DDS (the DDS behind rmw_cyclonedds_cpp,
`cyclonedds` from PyPI, no ROS at all) reads our topics, for tests/dds/vendors.rs.

usage: cyclone_reader.py NAMESPACE MODULE OUT_JSON

Subscribes with plain DDS to rt/NAMESPACE/mNNN/state (telecube_msgs/ModuleState)
and rt/NAMESPACE/world/cost (std_msgs/Float64), under the type names ROS 2 gives
them on the wire, and writes the first samples it decodes as JSON.
"""
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32, uint64
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


@dataclass
class ModuleState_(IdlStruct, typename="telecube_msgs::msg::dds_::ModuleState_"):
    tick: uint64
    id: uint32
    cell: array[int32, 3]
    arms: uint8
    latches: uint8
    registers: sequence[float64]
    gradient_positive: float64
    gradient_negative: float64


@dataclass
class Float64_(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64


def main():
    ns, module, out = sys.argv[1].strip("/"), int(sys.argv[2]), Path(sys.argv[3])
    # Cyclone's domain is its own setting: take ROS's.
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    states = DataReader(dp, Topic(dp, f"rt/{ns}/m{module:03d}/state", ModuleState_))
    costs = DataReader(dp, Topic(dp, f"rt/{ns}/world/cost", Float64_))
    got = {"states": [], "costs": []}
    end = time.monotonic() + 20
    while time.monotonic() < end and (len(got["states"]) < 5 or len(got["costs"]) < 5):
        for s in states.take(N=10):
            got["states"].append({"tick": s.tick, "id": s.id, "cell": list(s.cell), "registers": list(s.registers)})
        for c in costs.take(N=10):
            got["costs"].append(c.data)
        time.sleep(0.05)
    out.write_text(json.dumps(got))


if __name__ == "__main__":
    main()
