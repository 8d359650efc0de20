#!/usr/bin/env bash
# DDS Security's files for a team (docs/security.md): an identity CA and a permissions CA, one identity per
# participant (sim, cnmpc, mocap, coop and, per robot, agent-<id> and actuator-<id>), the governance (every
# coop topic ruled: authenticated, access-controlled, its data, metadata, discovery and liveliness encrypted)
# and each identity's permissions, granting exactly the topics that participant publishes and subscribes,
# both signed by the permissions CA. openssl only; EC prime256v1 keys.
#   deploy/security/make-pki.sh DIR [ROBOT_ID...]        (default robots: 1 2)
# Idempotent: existing CAs and keys in DIR are kept (a new robot gets its identity from the same CAs); the
# signed documents are remade each time. DIR keeps the CAs' private keys: on a deployment copy to each host
# only what its participants need (docs/security.md); never commit DIR. Env: COOP_PKI_DAYS (identities' and
# permissions' validity, default 365), COOP_PKI_DOMAINS ("MIN MAX", default "0 230": Cyclone 0.10.2 refuses a governance whose range goes beyond 230).
set -euo pipefail
dir=${1:?usage: make-pki.sh DIR [ROBOT_ID...]}
shift
robots=("$@")
[ ${#robots[@]} -gt 0 ] || robots=(1 2)
for r in "${robots[@]}"; do [[ "$r" =~ ^[0-9]+$ ]] || { echo "make-pki.sh: robot id '$r' is not a number" >&2; exit 2; }; done
days=${COOP_PKI_DAYS:-365}
read -r dmin dmax <<< "${COOP_PKI_DOMAINS:-0 230}"
command -v openssl > /dev/null || { echo "make-pki.sh: needs openssl" >&2; exit 2; }
mkdir -p "$dir"
chmod 700 "$dir"
cd "$dir"
umask 077

for ca in identity_ca permissions_ca; do
  [ -f $ca.key ] || openssl ecparam -name prime256v1 -genkey -noout -out $ca.key
  [ -f $ca.pem ] || openssl req -x509 -new -key $ca.key -sha256 -days 3650 -subj "/O=coop/CN=coop $ca" -out $ca.pem 2> /dev/null
done

# the topics each role writes and reads (besides ParticipantStatus and Stop, which every participant does both)
common="coop_ParticipantStatus coop_Stop"
declare -A pub sub
pub[sim]="coop_AgentState coop_TrueState coop_PlantSample coop_Mission"
sub[sim]="coop_AgentCommand coop_MocapFrame coop_ActuatorStatus"
pub[cnmpc]="coop_AgentCommand coop_ObjectPlan"
sub[cnmpc]="coop_AgentState"
pub[agent]="coop_AgentCommand coop_ObjectPlan"
sub[agent]="coop_AgentState coop_ObjectPlan"
pub[actuator]="coop_AgentState coop_ActuatorStatus"
sub[actuator]="coop_AgentCommand coop_MocapFrame coop_Rearm"
pub[mocap]="coop_MocapFrame"
sub[mocap]=""
pub[coop]="coop_Rearm"  # coop run / coop record / coop rearm: the recorder and the operator
sub[coop]="coop_AgentState coop_TrueState coop_PlantSample coop_AgentCommand coop_ObjectPlan coop_Mission coop_ActuatorStatus"
topics="coop_AgentState coop_TrueState coop_PlantSample coop_AgentCommand coop_ObjectPlan coop_Mission $common coop_MocapFrame coop_ActuatorStatus coop_Rearm"

names=(sim cnmpc mocap coop)
for r in "${robots[@]}"; do names+=("agent-$r" "actuator-$r"); done

# the governance: one domain rule, every topic by name (a topic without a rule cannot be created)
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">'
  echo '  <domain_access_rules><domain_rule>'
  echo "    <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
  echo '    <allow_unauthenticated_participants>false</allow_unauthenticated_participants>'
  echo '    <enable_join_access_control>true</enable_join_access_control>'
  echo '    <discovery_protection_kind>ENCRYPT</discovery_protection_kind>'
  echo '    <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>'
  echo '    <rtps_protection_kind>NONE</rtps_protection_kind>'
  echo '    <topic_access_rules>'
  for t in $topics; do
    echo "      <topic_rule><topic_expression>$t</topic_expression>"
    echo '        <enable_discovery_protection>true</enable_discovery_protection><enable_liveliness_protection>true</enable_liveliness_protection>'
    echo '        <enable_read_access_control>true</enable_read_access_control><enable_write_access_control>true</enable_write_access_control>'
    echo '        <metadata_protection_kind>ENCRYPT</metadata_protection_kind><data_protection_kind>ENCRYPT</data_protection_kind></topic_rule>'
  done
  echo '    </topic_access_rules>'
  echo '  </domain_rule></domain_access_rules>'
  echo '</dds>'
} > governance.xml
openssl smime -sign -in governance.xml -text -out governance.p7s -signer permissions_ca.pem -inkey permissions_ca.key

topic_list() { for t in "$@"; do printf '<topic>%s</topic>' "$t"; done; }
not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
for n in "${names[@]}"; do
  role=${n%%-*}
  if [ ! -f "$n.key" ]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$n.key"
    openssl req -new -key "$n.key" -subj "/O=coop/CN=$n" -out "$n.csr" 2> /dev/null
    openssl x509 -req -in "$n.csr" -CA identity_ca.pem -CAkey identity_ca.key -CAcreateserial -sha256 -days "$days" \
      -out "$n.pem" 2> /dev/null
    rm -f "$n.csr"
  fi
  subject=$(openssl x509 -noout -subject -nameopt RFC2253 -in "$n.pem" | sed 's/^subject=//')
  # shellcheck disable=SC2086
  {
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
    echo "  <permissions><grant name=\"$n\"><subject_name>$subject</subject_name>"
    echo "    <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>"
    echo "    <allow_rule><domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
    echo "      <publish><topics>$(topic_list $common ${pub[$role]})</topics></publish>"
    echo "      <subscribe><topics>$(topic_list $common ${sub[$role]})</topics></subscribe>"
    echo '    </allow_rule><default>DENY</default></grant></permissions>'
    echo '</dds>'
  } > "$n.permissions.xml"
  openssl smime -sign -in "$n.permissions.xml" -text -out "$n.permissions.p7s" -signer permissions_ca.pem -inkey permissions_ca.key
done
for f in governance.p7s "${names[@]/%/.permissions.p7s}"; do
  openssl smime -verify -in "$f" -CAfile permissions_ca.pem -out /dev/null 2> /dev/null || { echo "make-pki.sh: $f does not verify" >&2; exit 1; }
done
echo "make-pki.sh: $dir: CAs, ${#names[@]} identities (${names[*]}), governance and permissions (valid until $not_after UTC)"
