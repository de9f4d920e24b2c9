"""Another vendor's DDS Security reads a secured topic of ours: Eclipse
Cyclone DDS 0.10.2 (Debian's libddsc with its builtin security plugins,
through the cyclonedds Python binding built against it) joins the domain with
an SROS2 enclave of the same keystore and reads std_msgs/Float64 samples.

usage: cyclone_secure_reader.py KEYSTORE ENCLAVE TOPIC COUNT TIMEOUT_S OUT_JSON

TOPIC is the DDS name (rt/telecube/world/cost). Writes {"values": [...]} with
the first COUNT samples' values (fewer at the timeout), or {"error": ...} when
Cyclone refuses to make the reader.
"""
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path


def security_uri(enclave_dir):
    f = lambda name: "file:" + os.path.join(enclave_dir, name)
    return f"""<CycloneDDS><Domain id="any"><Security>
  <Authentication>
    <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
    <IdentityCA>{f('identity_ca.cert.pem')}</IdentityCA>
    <IdentityCertificate>{f('cert.pem')}</IdentityCertificate>
    <PrivateKey>{f('key.pem')}</PrivateKey>
  </Authentication>
  <AccessControl>
    <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
    <PermissionsCA>{f('permissions_ca.cert.pem')}</PermissionsCA>
    <Governance>{f('governance.p7s')}</Governance>
    <Permissions>{f('permissions.p7s')}</Permissions>
  </AccessControl>
  <Cryptographic>
    <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
  </Cryptographic>
</Security></Domain></CycloneDDS>"""


def main():
    keystore, enclave, topic, count, timeout, out = sys.argv[1:7]
    count, timeout, out = int(count), float(timeout), Path(out)
    enclave_dir = os.path.realpath(os.path.join(keystore, "enclaves", enclave.lstrip("/")))
    os.environ["CYCLONEDDS_URI"] = security_uri(enclave_dir)  # read when the participant is made

    from cyclonedds.core import DDSException, Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    import cyclonedds.idl.types as t

    @dataclass
    class Float64_(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
        data: t.float64

    try:
        participant = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
        reader = DataReader(participant, Topic(participant, topic, Float64_),
                            qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(100)))
    except DDSException as e:
        out.write_text(json.dumps({"error": str(e)}))
        return
    values = []
    end = time.monotonic() + timeout
    while time.monotonic() < end and len(values) < count:
        values.extend(s.data for s in reader.take(N=100))
        time.sleep(0.02)
    out.write_text(json.dumps({"values": values[:count]}))
    print(f"read {len(values)} samples", flush=True)


if __name__ == "__main__":
    main()
