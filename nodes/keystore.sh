#!/usr/bin/env bash
# An SROS2 keystore for the suite (or any ROS 2 graph), with openssl only: the
# layout and files `ros2 security create_keystore` and `create_enclave` make,
# and each enclave's permissions from a policy of the topics it really uses.
#
#   nodes/keystore.sh KEYSTORE [POLICY]      # POLICY: params/security/telecube.policy
#   export ROS_SECURITY_KEYSTORE=$PWD/KEYSTORE ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce
#   lattice_world --ros-args --enclave /telecube/lattice_world ...
#
# Layout (sros2's):
#   public/ca.cert.pem (self-signed CA, CN=sros2testCA), identity_ca.cert.pem and
#     permissions_ca.cert.pem -> ca.cert.pem;  private/ca.key.pem (and links)
#   enclaves/governance.xml, governance.p7s (signed by the permissions CA)
#   enclaves/<enclave>/cert.pem (CN=<enclave>), key.pem, permissions.xml,
#     permissions.p7s, and links to governance.p7s and both CA certificates
# Keys ECDSA P-256 (PKCS#8, unencrypted, as sros2), SHA-256 signatures,
# S/MIME (openssl smime -sign -text) for the signed documents; certificates
# valid from a day ago for SROS2_DAYS. Governance as sros2's: no
# unauthenticated participants, join access control, discovery and liveliness
# encrypted, every topic read- and write-controlled and encrypted.
#
# POLICY, one directive a line ('#' comments):
#   common   [publish TOPIC...] [subscribe TOPIC...]   topics every enclave has
#   enclave  /a/path [publish TOPIC...] [subscribe TOPIC...]
#   publish TOPIC... / subscribe TOPIC...              continue the line above
# TOPIC is the DDS name on the wire (rt/telecube/world/bodies, rq/...Request,
# rr/...Reply) with fnmatch wildcards (* also matches /).
#
# Environment:
#   ROS_DOMAIN_ID          the domain governance and permissions allow (default 0, as sros2)
#   SROS2_DOMAINS          instead: "N" or "MIN-MAX" (e.g. 0-232)
#   SROS2_RTPS_PROTECTION  rtps_protection_kind (default SIGN, as sros2)
#   SROS2_ROS_DISCOVERY    1 (default): every enclave may use ros_discovery_info
#   SROS2_PARTITIONS       partitions added to every rule (default none, as ROS 2)
#   SROS2_CA_CN, SROS2_DAYS  the CA's name (sros2testCA) and validity (3650 days)
#
# Running it again keeps the CA, governance, certificates and keys, and
# writes every enclave's permissions anew (after a change of policy).
set -euo pipefail
set -f   # no pathname expansion anywhere: topic and partition expressions contain * ? [

die() { echo "keystore.sh: $*" >&2; exit 1; }
[ $# -ge 1 ] && [ $# -le 2 ] || { sed -n 2,40p "$0" >&2; exit 2; }
command -v openssl >/dev/null || die "openssl not found"

KS=$1
SPEC=${2:-$(dirname "$0")/../params/security/telecube.policy}
DOMAINS=${SROS2_DOMAINS:-${ROS_DOMAIN_ID:-0}}
RTPS_PROT=${SROS2_RTPS_PROTECTION:-SIGN}
ROS_DISC=${SROS2_ROS_DISCOVERY:-1}
CA_CN=${SROS2_CA_CN:-sros2testCA}
PARTS=${SROS2_PARTITIONS:-}
DAYS=${SROS2_DAYS:-3650}

case "$DOMAINS" in
  *-*) DMIN=${DOMAINS%-*}; DMAX=${DOMAINS#*-}
       [[ $DMIN =~ ^[0-9]+$ && $DMAX =~ ^[0-9]+$ ]] || die "bad SROS2_DOMAINS '$DOMAINS'"
       DOMAINS_XML_IND() { printf '%s<id_range>\n%s  <min>%s</min>\n%s  <max>%s</max>\n%s</id_range>\n' "$1" "$1" "$DMIN" "$1" "$DMAX" "$1"; } ;;
  *)   [[ $DOMAINS =~ ^[0-9]+$ ]] || die "bad domain id '$DOMAINS'"
       DOMAINS_XML_IND() { printf '%s<id>%s</id>\n' "$1" "$DOMAINS"; } ;;
esac
case "$RTPS_PROT" in NONE|SIGN|ENCRYPT|SIGN_WITH_ORIGIN_AUTHENTICATION|ENCRYPT_WITH_ORIGIN_AUTHENTICATION) ;;
  *) die "bad SROS2_RTPS_PROTECTION '$RTPS_PROT'";; esac

mkdir -p "$KS"
KS=$(cd "$KS" && pwd)
PUB=$KS/public; PRIV=$KS/private; ENC=$KS/enclaves
mkdir -p "$PUB" "$PRIV" "$ENC"
chmod 700 "$PRIV"

TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT

# dates for openssl ca: now-1day .. now+DAYS (UTC), format YYYYMMDDHHMMSSZ
START=$(date -u -d '-1 day' +%Y%m%d%H%M%SZ)
END=$(date -u -d "+$DAYS days" +%Y%m%d%H%M%SZ)

# minimal 'openssl ca' setup so we can set the start date and the exact extensions
mkdir -p "$TMP/newcerts"; : > "$TMP/index.txt"; openssl rand -hex 16 > "$TMP/serial"
cat > "$TMP/ca.cnf" <<EOF
[ ca ]
default_ca = CA_default
[ CA_default ]
dir             = $TMP
database        = \$dir/index.txt
new_certs_dir   = \$dir/newcerts
serial          = \$dir/serial
default_md      = sha256
policy          = policy_cn
unique_subject  = no
copy_extensions = none
email_in_dn     = no
name_opt        = ca_default
cert_opt        = ca_default
[ policy_cn ]
commonName = supplied
[ ext_ca ]
basicConstraints = critical,CA:TRUE,pathlen:1
subjectKeyIdentifier = none
authorityKeyIdentifier = none
[ ext_leaf ]
basicConstraints = CA:FALSE
subjectKeyIdentifier = none
authorityKeyIdentifier = none
[ req ]
distinguished_name = req_dn
string_mask = utf8only
prompt = no
[ req_dn ]
CN = unused
EOF

gen_key() { # $1 = output path: ECDSA P-256, PKCS#8 PEM, no encryption (as sros2)
  ( umask 077; openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 \
      -pkeyopt ec_param_enc:named_curve -out "$1" 2>/dev/null ) || die "key generation failed"
}

make_csr() { # $1 key $2 CN $3 out
  local cn=${2//\//\\/}   # '/' must be escaped as '\/' in -subj
  openssl req -new -config "$TMP/ca.cnf" -key "$1" -subj "/CN=$cn" -utf8 -sha256 -out "$3" \
    || die "CSR failed for CN=$2"
}

# symlink helper: ln -sfn relative target
link() { ln -sfn "$1" "$2"; }

# ---------------------------------------------------------------- CA (create_keystore)
if [ -f "$PUB/permissions_ca.cert.pem" ] && [ -f "$PRIV/permissions_ca.key.pem" ] &&
   [ -f "$PUB/identity_ca.cert.pem" ] && [ -f "$PRIV/identity_ca.key.pem" ]; then
  echo "found CA key and cert, not creating new ones!"
else
  echo "creating new CA key/cert pair"
  gen_key "$PRIV/ca.key.pem"
  make_csr "$PRIV/ca.key.pem" "$CA_CN" "$TMP/ca.csr"
  openssl ca -batch -config "$TMP/ca.cnf" -selfsign -keyfile "$PRIV/ca.key.pem" \
    -in "$TMP/ca.csr" -out "$PUB/ca.cert.pem" -extensions ext_ca -notext -rand_serial \
    -startdate "$START" -enddate "$END" -utf8 2>"$TMP/ca.log" || { cat "$TMP/ca.log" >&2; die "CA signing failed"; }
  link ca.cert.pem "$PUB/identity_ca.cert.pem"
  link ca.cert.pem "$PUB/permissions_ca.cert.pem"
  link ca.key.pem "$PRIV/identity_ca.key.pem"
  link ca.key.pem "$PRIV/permissions_ca.key.pem"
fi

smime_sign() { # $1 in.xml $2 out.p7s : S/MIME multipart/signed, text, detached, SHA-256
  openssl smime -sign -text -md sha256 -in "$1" -out "$2" \
    -signer "$PUB/permissions_ca.cert.pem" -inkey "$PRIV/permissions_ca.key.pem" \
    || die "signing $1 failed"
}

# ---------------------------------------------------------------- governance
if [ -f "$ENC/governance.xml" ]; then
  echo "found governance file, not creating a new one!"
else
  echo "creating governance file: $ENC/governance.xml"
  {
    cat <<'EOF'
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
EOF
    DOMAINS_XML_IND '        '
    cat <<EOF
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$RTPS_PROT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  } > "$ENC/governance.xml"
fi
if [ -f "$ENC/governance.p7s" ] && [ "$ENC/governance.p7s" -nt "$ENC/governance.xml" ]; then
  echo "found signed governance file, not creating a new one!"
else
  echo "creating signed governance file: $ENC/governance.p7s"
  smime_sign "$ENC/governance.xml" "$ENC/governance.p7s"
fi

# ---------------------------------------------------------------- parse spec
declare -a ENCLAVES=()
declare -A PUBS=() SUBS=()
COMMON_PUB=""; COMMON_SUB=""
cur=""; mode=""
add_topic() { # $1 = topic
  local t=$1
  if [ "$cur" = "@common" ]; then
    if [ "$mode" = publish ]; then COMMON_PUB+="$t"$'\n'; else COMMON_SUB+="$t"$'\n'; fi
  else
    if [ "$mode" = publish ]; then PUBS[$cur]+="$t"$'\n'; else SUBS[$cur]+="$t"$'\n'; fi
  fi
}
lineno=0
while IFS= read -r line || [ -n "$line" ]; do
  lineno=$((lineno+1))
  line=${line%%#*}
  read -r -a w <<<"$line" || true
  [ ${#w[@]} -eq 0 ] && continue
  i=0
  case "${w[0]}" in
    enclave)
      [ ${#w[@]} -ge 2 ] || die "line $lineno: 'enclave' needs a path"
      e=${w[1]}
      [[ $e =~ ^(/[A-Za-z0-9_]+)+$ ]] || die "line $lineno: bad enclave path '$e' (want /a/b_c, letters digits _)"
      cur=$e; mode=""
      [ -n "${PUBS[$e]+x}" ] || { ENCLAVES+=("$e"); PUBS[$e]=""; SUBS[$e]=""; }
      i=2 ;;
    common) cur="@common"; mode=""; i=1 ;;
    publish|subscribe) [ -n "$cur" ] || die "line $lineno: '${w[0]}' before any enclave/common line"; i=0 ;;
    *) die "line $lineno: unknown directive '${w[0]}'" ;;
  esac
  while [ $i -lt ${#w[@]} ]; do
    case "${w[$i]}" in
      publish|subscribe) mode=${w[$i]} ;;
      *) [ -n "$mode" ] || die "line $lineno: topic '${w[$i]}' before 'publish' or 'subscribe'"
         add_topic "${w[$i]}" ;;
    esac
    i=$((i+1))
  done
done < <(if [ "$SPEC" = - ]; then cat; else cat -- "$SPEC"; fi)

xml_esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g'; }

topics_block() { # $1 = publish|subscribe $2 = newline-separated topics (sorted, unique)
  printf '        <%s>\n          <topics>\n' "$1"
  printf '%s' "$2" | while IFS= read -r t; do
    [ -n "$t" ] && printf '            <topic>%s</topic>\n' "$(printf '%s' "$t" | xml_esc)"
  done
  printf '          </topics>\n'
  if [ -n "$PARTS" ]; then
    printf '          <partitions>\n'
    for p in $PARTS; do printf '            <partition>%s</partition>\n' "$(printf '%s' "$p" | xml_esc)"; done
    printf '          </partitions>\n'
  fi
  printf '        </%s>\n' "$1"
}

iso_date() { # openssl x509 date ("Jan  2 03:04:05 2026 GMT") -> 2026-01-02T03:04:05
  date -u -d "$1" +%Y-%m-%dT%H:%M:%S
}

# ---------------------------------------------------------------- enclaves (create_enclave)
for e in "${ENCLAVES[@]}"; do
  echo "creating enclave: '$e'"
  d=$ENC/${e#/}
  mkdir -p "$d"
  rel=$(realpath --relative-to="$d" "$ENC")      # e.g. ../..
  link "$rel/../public/identity_ca.cert.pem" "$d/identity_ca.cert.pem"
  link "$rel/../public/permissions_ca.cert.pem" "$d/permissions_ca.cert.pem"
  link "$rel/governance.p7s" "$d/governance.p7s"

  if [ -f "$d/cert.pem" ] && [ -f "$d/key.pem" ]; then
    echo "found cert and key; not creating new ones!"
  else
    echo "creating cert and key"
    gen_key "$d/key.pem"
    make_csr "$d/key.pem" "$e" "$TMP/leaf.csr"
    openssl ca -batch -config "$TMP/ca.cnf" -cert "$PUB/identity_ca.cert.pem" \
      -keyfile "$PRIV/identity_ca.key.pem" -in "$TMP/leaf.csr" -out "$d/cert.pem" \
      -extensions ext_leaf -notext -rand_serial -startdate "$START" -enddate "$END" -utf8 \
      2>"$TMP/ca.log" || { cat "$TMP/ca.log" >&2; die "signing cert for $e failed"; }
  fi

  nb=$(iso_date "$(openssl x509 -in "$d/cert.pem" -noout -startdate | cut -d= -f2)")
  na=$(iso_date "$(openssl x509 -in "$d/cert.pem" -noout -enddate | cut -d= -f2)")
  pubs=$(printf '%s%s' "${PUBS[$e]}" "$COMMON_PUB" | sed '/^$/d' | LC_ALL=C sort -u)
  subs=$(printf '%s%s' "${SUBS[$e]}" "$COMMON_SUB" | sed '/^$/d' | LC_ALL=C sort -u)
  [ -n "$pubs" ] && pubs+=$'\n'
  [ -n "$subs" ] && subs+=$'\n'
  if [ -z "$pubs" ] && [ -z "$subs" ] && [ "$ROS_DISC" != 1 ]; then
    die "enclave $e has no topics at all (a grant needs at least one rule)"
  fi

  {
    printf '%s\n' '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
    printf '  <permissions>\n'
    printf '    <grant name="%s">\n' "$e"
    printf '      <subject_name>CN=%s</subject_name>\n' "$e"
    printf '      <validity>\n        <not_before>%s</not_before>\n        <not_after>%s</not_after>\n      </validity>\n' "$nb" "$na"
    if [ -n "$pubs$subs" ]; then
      printf '      <allow_rule>\n        <domains>\n'
      DOMAINS_XML_IND '          '
      printf '        </domains>\n'
      # rustdds requires the order: domains, publish*, subscribe*, relay*
      [ -n "$pubs" ] && topics_block publish "$pubs"
      [ -n "$subs" ] && topics_block subscribe "$subs"
      printf '      </allow_rule>\n'
    fi
    if [ "$ROS_DISC" = 1 ]; then
      printf '      <allow_rule>\n        <domains>\n'
      DOMAINS_XML_IND '          '
      printf '        </domains>\n'
      topics_block publish 'ros_discovery_info'$'\n'
      topics_block subscribe 'ros_discovery_info'$'\n'
      printf '      </allow_rule>\n'
    fi
    printf '      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n'
  } > "$d/permissions.xml"
  smime_sign "$d/permissions.xml" "$d/permissions.p7s"
done

echo "all done! enjoy your keystore in $KS"
