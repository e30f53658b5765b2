#!/usr/bin/env bash
# Creates what railsan needs to run with DDS-Security (docs/security.md): an identity CA and a
# permissions CA, the signed domain governance, and for each process an identity (ECDSA P-256 key
# and certificate signed by the identity CA) with its signed permissions.
#
#   deploy/security/make-pki.sh DIR [--agents N] [--domains MIN-MAX] [--days D]
#
# DIR afterwards (run with `--security DIR`; every process reads the files of its own identity):
#   identity_ca.pem  permissions_ca.pem  governance.xml  governance.p7s
#   server/ wifi/ agent-0/ ... agent-<N-1>/    cert.pem key.pem permissions.xml permissions.p7s
#   private/                                   the two CA keys (keep them off the robots)
# Access control: only `server` writes the station map, heatmap, episode control and agent
# results; `agent-K` writes hello, actions and telemetry in partition agent/K only and reads only
# its own results; `wifi` writes the crowd observations; only the server reads them and the
# agents' messages. Every topic is encrypted (AES-GCM) and unauthenticated participants are refused.
#
# Running it again keeps the CAs and existing identities and adds missing ones (a larger fleet);
# --renew re-signs governance and every permissions file (after editing the templates here).
set -euo pipefail
usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-0}"; }
dir="" agents=8 domains="0-232" days=3650 renew=0
while (($#)); do
  case "$1" in
    -h|--help) usage 0 ;;
    --agents) agents=${2:?--agents needs a number}; shift 2 ;;
    --domains) domains=${2:?--domains needs MIN-MAX}; shift 2 ;;
    --days) days=${2:?--days needs a number}; shift 2 ;;
    --renew) renew=1; shift ;;
    -*) echo "make-pki: unknown option $1" >&2; usage 2 ;;
    *) [[ -z "$dir" ]] || { echo "make-pki: one DIR only (got $dir and $1)" >&2; exit 2; }; dir=$1; shift ;;
  esac
done
[[ -n "$dir" ]] || { echo "make-pki: missing DIR" >&2; usage 2; }
[[ "$agents" =~ ^[0-9]+$ ]] && ((agents >= 1 && agents <= 65536)) || { echo "make-pki: --agents $agents: expected 1..65536" >&2; exit 2; }
[[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] && ((BASH_REMATCH[1] <= BASH_REMATCH[2] && BASH_REMATCH[2] <= 232)) ||
  { echo "make-pki: --domains $domains: expected MIN-MAX within 0-232" >&2; exit 2; }
dmin=${BASH_REMATCH[1]} dmax=${BASH_REMATCH[2]}
[[ "$days" =~ ^[0-9]+$ ]] && ((days >= 1)) || { echo "make-pki: --days $days: expected a positive number" >&2; exit 2; }
command -v openssl >/dev/null || { echo "make-pki: openssl is not installed (apt-get install openssl)" >&2; exit 2; }

mkdir -p "$dir/private"
chmod 700 "$dir/private"
cd "$dir"
quiet() { "$@" >/dev/null 2>openssl.err || { cat openssl.err >&2; rm -f openssl.err; echo "make-pki: failed: $*" >&2; exit 1; }; rm -f openssl.err; }

# A self-signed CA (ECDSA P-256), unless it exists.
make_ca() {  # name subject
  [[ -f "$1.pem" && -f "private/$1.key" ]] && return
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "private/$1.key"
  quiet openssl req -new -x509 -sha256 -days "$days" -key "private/$1.key" -out "$1.pem" -subj "$2" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
}
make_ca identity_ca "/O=railsan/CN=railsan identity CA"
make_ca permissions_ca "/O=railsan/CN=railsan permissions CA"

# S/MIME signature by the permissions CA (what Fast DDS's Access-Permissions plugin verifies).
sign() { quiet openssl smime -sign -in "$1" -text -out "$2" -signer permissions_ca.pem -inkey private/permissions_ca.key; }

valid_from=$(date -u +%Y-%m-%dT%H:%M:%S -d '-1 day')
valid_to=$(date -u +%Y-%m-%dT%H:%M:%S -d "+$days days")
domain_xml="<domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"

if [[ ! -f governance.p7s || $renew == 1 ]]; then
  cat > governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- railsan domain governance (deploy/security/make-pki.sh): authenticated, access-controlled and
     encrypted everything; participants without a certificate of the identity CA are refused. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_domain_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domain_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>railsan/*</topic_expression>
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
XML
  sign governance.xml governance.p7s
fi

# <publish>/<subscribe> of a grant: topics (space-separated) in an optional partition.
rule() {  # kind partition topic...
  local kind=$1 partition=$2; shift 2
  printf '        <%s>\n          <topics>' "$kind"
  printf '<topic>%s</topic>' "$@"
  printf '</topics>\n'
  [[ -n "$partition" ]] && printf '          <partitions><partition>%s</partition></partitions>\n' "$partition"
  printf '        </%s>\n' "$kind"
}

identity() {  # name rules...
  local name=$1; shift
  mkdir -p "$name"
  if [[ ! -f "$name/cert.pem" || ! -f "$name/key.pem" ]]; then
    quiet openssl ecparam -name prime256v1 -genkey -noout -out "$name/key.pem"
    chmod 600 "$name/key.pem"
    quiet openssl req -new -sha256 -key "$name/key.pem" -out "$name/cert.csr" -subj "/O=railsan/CN=$name"
    quiet openssl x509 -req -sha256 -days "$days" -in "$name/cert.csr" -CA identity_ca.pem -CAkey private/identity_ca.key \
      -CAcreateserial -CAserial private/identity_ca.srl -out "$name/cert.pem"
    rm -f "$name/cert.csr"
  fi
  [[ -f "$name/permissions.p7s" && $renew == 0 ]] && return
  {
    cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- permissions of railsan identity $name (deploy/security/make-pki.sh) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name,O=railsan</subject_name>
      <validity><not_before>$valid_from</not_before><not_after>$valid_to</not_after></validity>
      <allow_rule>
        $domain_xml
XML
    printf '%s\n' "$@"
    cat <<XML
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  } > "$name/permissions.xml"
  sign "$name/permissions.xml" "$name/permissions.p7s"
}

T=railsan
identity server \
  "$(rule publish "" $T/station_map $T/heatmap $T/episode_control $T/server_status)" \
  "$(rule publish "agent/*" $T/agent_result)" \
  "$(rule subscribe "agent/*" $T/agent_hello $T/agent_action $T/agent_telemetry)" \
  "$(rule subscribe "" $T/clusters)"
identity wifi "$(rule publish "" $T/clusters $T/people)"
# railsan-dashboard reads and never writes.
identity dashboard \
  "$(rule subscribe "" $T/station_map $T/heatmap $T/episode_control $T/server_status)" \
  "$(rule subscribe "agent/*" $T/agent_result $T/agent_hello $T/agent_telemetry)"
for ((k = 0; k < agents; ++k)); do
  identity "agent-$k" \
    "$(rule publish "agent/$k" $T/agent_hello $T/agent_action $T/agent_telemetry)" \
    "$(rule subscribe "" $T/station_map $T/heatmap $T/episode_control)" \
    "$(rule subscribe "agent/$k" $T/agent_result)"
done
echo "make-pki: $dir holds the CAs, governance and identities server, wifi, dashboard, agent-0 .. agent-$((agents - 1))"
