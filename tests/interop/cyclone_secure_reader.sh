#!/usr/bin/env bash
# Another vendor's DDS Security against ours: builds cyclone_secure_reader.c
# with Debian's Cyclone DDS (cyclonedds-dev: idlc, headers, libddsc;
# libddsc0debian: the builtin authentication, access control and crypto
# plugins) and runs it with an enclave of an SROS2 keystore.
#   cyclone_secure_reader.sh DOMAIN TOPIC ENCLAVE_DIR COUNT SECONDS
# Prints the samples' values, one a line. Exit 0: all COUNT samples came;
# 1: they did not; 2: Cyclone DDS or a C compiler is not installed
# (.ci/packages installs it); 3: the reader did not build; 64: usage.
# CYCLONE_TRACE=FILE writes Cyclone's finest trace there.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 5 ] || { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 64; }

plugins=$(dirname "$(ls /usr/lib/*/libddsc0debian/libdds_security_crypto.so /usr/lib/libdds_security_crypto.so 2>/dev/null | head -1)" 2>/dev/null || true)
if ! command -v idlc >/dev/null || ! command -v cc >/dev/null || [ ! -e /usr/include/dds/dds.h ] || [ -z "$plugins" ] || [ "$plugins" = . ]; then
  echo "cyclone_secure_reader.sh: needs Debian's cyclonedds-dev and libddsc0debian (.ci/packages)" >&2
  exit 2
fi

build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
cat > "$build/Float64.idl" <<'IDL'
module std_msgs { module msg { module dds_ { @final struct Float64_ { double data; }; }; }; };
IDL
(cd "$build" && idlc Float64.idl && cc -O1 -Wall -o reader "$here/cyclone_secure_reader.c" Float64.c -I. -lddsc) ||
  { echo "cyclone_secure_reader.sh: the reader did not build" >&2; exit 3; }

# The plugins are loaded by name (dds_security_auth ...) from the library path.
export LD_LIBRARY_PATH=$plugins${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
if [ -n "${CYCLONE_TRACE:-}" ]; then
  export CYCLONEDDS_URI="<CycloneDDS><Domain id=\"any\"><Tracing><Verbosity>finest</Verbosity><OutputFile>$CYCLONE_TRACE</OutputFile></Tracing></Domain></CycloneDDS>"
fi
"$build/reader" "$@"
