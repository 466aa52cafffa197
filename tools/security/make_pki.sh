#!/usr/bin/env bash
# The deployment's DDS security material (issue 7, DDS Security 1.1 with Fast DDS's PKI-DH,
# access-control and AES-GCM-GMAC plugins): one certificate authority that is both the identity
# CA and the permissions CA, a key and certificate per service signed by it, and the governance
# and per-service permissions documents, signed by the CA (S/MIME, as the builtin
# access-control plugin reads them).
#
#   tools/security/make_pki.sh OUT_DIR [SERVICE ...]
#
# Default services: every vsearch service and the launcher. OUT_DIR gets:
#   ca.key.pem, ca.cert.pem                the deployment CA (ECDSA P-256, 10 years)
#   <service>.key.pem, <service>.cert.pem  each participant's identity (subject CN=<service>, O=vsearch)
#   governance.xml, governance.p7s         no unauthenticated participants, join and topic access
#                                          control on every topic, discovery, liveliness and data encrypted
#   permissions/<service>.xml, .p7s        what each may publish and subscribe (all vsearch topics),
#                                          DENY otherwise
# Domains 0..232. Keys are written 0600. Re-running replaces the service material and keeps an
# existing CA (so certificates already deployed stay valid); delete OUT_DIR to start over.
set -euo pipefail
out=${1:?usage: make_pki.sh OUT_DIR [SERVICE ...]}
shift
services=("$@")
[ ${#services[@]} -gt 0 ] || services=(sim_plant map_server visibility_map planner rating_worker hrp2_gateway recognizer recorder replay vsearch)
command -v openssl > /dev/null || { echo "make_pki.sh: openssl is missing (apt install openssl)" >&2; exit 2; }
for s in "${services[@]}"; do
  [[ "$s" =~ ^[A-Za-z0-9_-]+$ ]] || { echo "make_pki.sh: bad service name '$s' (letters, digits, _ and - only)" >&2; exit 2; }
done
mkdir -p "$out/permissions"
umask 077
if [ ! -f "$out/ca.key.pem" ] || [ ! -f "$out/ca.cert.pem" ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/ca.key.pem"
  openssl req -new -x509 -sha256 -days 3650 -key "$out/ca.key.pem" -out "$out/ca.cert.pem" \
    -subj "/O=vsearch/CN=vsearch deployment CA" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2> /dev/null
fi
not_before=$(date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+10 years" +%Y-%m-%dT%H:%M:%S)
sign() {  # sign IN OUT: S/MIME, clear text, by the CA
  openssl smime -sign -in "$1" -text -out "$2" -signer "$out/ca.cert.pem" -inkey "$out/ca.key.pem"
}
cat > "$out/governance.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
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
XML
sign "$out/governance.xml" "$out/governance.p7s"
for s in "${services[@]}"; do
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/$s.key.pem"
  openssl req -new -sha256 -key "$out/$s.key.pem" -subj "/O=vsearch/CN=$s" -out "$out/$s.csr.pem"
  openssl x509 -req -sha256 -days 3650 -in "$out/$s.csr.pem" -CA "$out/ca.cert.pem" -CAkey "$out/ca.key.pem" \
    -set_serial "0x$(openssl rand -hex 8)" -out "$out/$s.cert.pem" 2> /dev/null
  rm -f "$out/$s.csr.pem"
  cat > "$out/permissions/$s.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$s">
      <subject_name>CN=$s,O=vsearch</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$out/permissions/$s.xml" "$out/permissions/$s.p7s"
done
chmod 644 "$out"/*.cert.pem "$out"/governance.* "$out"/permissions/*
echo "DDS security material for ${#services[@]} participants in $out (CA: $out/ca.cert.pem)"
