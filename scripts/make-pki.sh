#!/usr/bin/env bash
# make-pki.sh: the DDS Security files of one armtwin domain (docs/security.md).
#
#   scripts/make-pki.sh DIR [--ca-dir CADIR] [--domains MIN-MAX] [--days N] [--renew]
#
# Makes, with openssl, in DIR (what the services load: nothing secret to
# the domain as a whole is in it):
#   ca.pem                 the CA: identity CA and permissions CA of the domain
#   governance.xml/.p7s    the domain's rules, signed by the CA: discovery,
#                          liveliness and data encrypted, every topic's readers
#                          and writers checked, unauthenticated participants refused
#   ROLE/cert.pem          for each ROLE of twin, agent, injector, observer,
#   ROLE/key.pem           viewer: its identity (subject "CN=armtwin ROLE,O=armtwin"),
#   ROLE/permissions.xml   its key (readable by its owner only), and what it may
#   ROLE/permissions.p7s   publish and subscribe to, signed by the CA
# and in CADIR (default DIR.ca, beside DIR; keep it off the hosts):
#   ca.key, ca.srl         the CA's private key and serial, mode 0600 in a 0700
#                          directory: only --renew needs them
# A host gets DIR's ca.pem, governance and the ROLE directories of the roles
# it runs; never CADIR.
#
# --ca-dir CADIR     where the CA's key is made, or read with --renew
#                    (default DIR.ca); must not be inside DIR
# --domains MIN-MAX  the domain ids the files are for (default 0-232)
# --days N           how long the identities and permissions are valid (default 365)
# --renew            DIR exists: keep its CA (the key from CADIR; an older
#                    DIR/private/ca.key is moved out to CADIR) and issue every
#                    role's identity, permissions and the governance again
# --no-payload-encryption
#                    encrypt each message once, as a whole (submessage protection,
#                    which covers the payload), not the payload a second time
#                    inside it: cheaper, and the same on the wire to an attacker;
#                    only a relay that stores payloads would then hold them in clear
#
# Nothing half-made is left as if complete: the files are made in a temporary
# directory and moved into place only when all of them are there.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }

dir=""
ca_dir=""
domains="0-232"
days=365
renew=0
data_protection=ENCRYPT
while [[ $# -gt 0 ]]; do
  case "$1" in
    --ca-dir) ca_dir="${2:?--ca-dir needs a directory}"; shift 2 ;;
    --domains) domains="${2:?--domains needs MIN-MAX}"; shift 2 ;;
    --days) days="${2:?--days needs a number}"; shift 2 ;;
    --renew) renew=1; shift ;;
    --no-payload-encryption) data_protection=NONE; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make-pki.sh: unknown option '$1'" >&2; usage >&2; exit 1 ;;
    *)
      if [[ -n "$dir" ]]; then echo "make-pki.sh: one DIR only, got '$dir' and '$1'" >&2; exit 1; fi
      dir="$1"; shift ;;
  esac
done
[[ -n "$dir" ]] || { echo "make-pki.sh: give the directory to make (DIR)" >&2; usage >&2; exit 1; }
command -v openssl >/dev/null || { echo "make-pki.sh: openssl is not installed (scripts/install-deps.sh)" >&2; exit 1; }
if ! [[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] || (( BASH_REMATCH[1] > BASH_REMATCH[2] || BASH_REMATCH[2] > 232 )); then
  echo "make-pki.sh: --domains '$domains': expected MIN-MAX with 0 <= MIN <= MAX <= 232" >&2; exit 1
fi
domain_min="${BASH_REMATCH[1]}"
domain_max="${BASH_REMATCH[2]}"
if ! [[ "$days" =~ ^[0-9]+$ ]] || (( days < 1 )); then
  echo "make-pki.sh: --days '$days': expected a whole number of days, at least 1" >&2; exit 1
fi
dir="${dir%/}"
ca_dir="${ca_dir:-$dir.ca}"
ca_dir="${ca_dir%/}"
# The CA's key never where the services look: not DIR, nothing inside it.
dir_abs="$(realpath -m "$dir")"
ca_abs="$(realpath -m "$ca_dir")"
if [[ "$ca_abs" == "$dir_abs" || "$ca_abs" == "$dir_abs"/* ]]; then
  echo "make-pki.sh: --ca-dir '$ca_dir' is inside '$dir', which the services load: give a directory beside it" >&2
  exit 1
fi
if (( renew )); then
  [[ -f "$dir/ca.pem" ]] || { echo "make-pki.sh: --renew: '$dir' has no ca.pem to keep" >&2; exit 1; }
  if [[ ! -f "$ca_dir/ca.key" && -f "$dir/private/ca.key" ]]; then
    # The older layout kept the key inside DIR: moved out, once.
    mkdir -p -m 0700 "$ca_dir"
    mv "$dir/private/ca.key" "$ca_dir/ca.key"
    [[ -f "$dir/private/ca.srl" ]] && mv "$dir/private/ca.srl" "$ca_dir/ca.srl"
    rmdir "$dir/private" 2>/dev/null || true
    echo "make-pki.sh: moved the CA's key out of '$dir' to '$ca_dir' (the services load '$dir')"
  fi
  [[ -f "$ca_dir/ca.key" ]] ||
    { echo "make-pki.sh: --renew: no CA key in '$ca_dir' (ca.key; --ca-dir says where it is)" >&2; exit 1; }
elif [[ -e "$dir" && -n "$(ls -A "$dir" 2>/dev/null)" ]]; then
  echo "make-pki.sh: '$dir' exists and is not empty; give a new directory, or --renew to keep its CA" >&2
  exit 1
elif [[ -e "$ca_dir/ca.key" ]]; then
  echo "make-pki.sh: '$ca_dir' already holds a CA key; give another --ca-dir, or --renew to keep that CA" >&2
  exit 1
fi

parent="$(dirname "$dir")"
mkdir -p "$parent"
work="$(mktemp -d "$parent/.make-pki.XXXXXX")"
trap 'rm -rf "$work"' EXIT
umask 077
# The CA's key and serial while making: beside the work, never inside it.
mkdir -p "$work/ca"
ca_key="$work/ca/ca.key"
ca_serial="$work/ca/ca.srl"

# Keys: ECDSA on P-256, certificates signed with SHA-256 (PKI-DH's
# ECDSA-SHA256 identities).
new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }

if (( renew )); then
  cp "$dir/ca.pem" "$work/ca.pem"
  cp "$ca_dir/ca.key" "$ca_key"
  [[ -f "$ca_dir/ca.srl" ]] && cp "$ca_dir/ca.srl" "$ca_serial"
else
  new_key "$ca_key"
  # The CA lives ten times as long as what it signs, at least ten years.
  ca_days=$(( days * 10 > 3650 ? days * 10 : 3650 ))
  openssl req -x509 -new -key "$ca_key" -sha256 -days "$ca_days" \
    -subj "/O=armtwin/CN=armtwin CA" -out "$work/ca.pem" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2>/dev/null
fi

# Signs $1 (XML) into $2 (S/MIME, as DDS Security reads it) with the CA.
sign() {
  openssl smime -sign -in "$1" -text -out "$2" -signer "$work/ca.pem" -inkey "$ca_key" 2>/dev/null
}

not_before="$(date -u +%Y-%m-%dT%H:%M:%S)"
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"
domain_xml="<domains><id_range><min>$domain_min</min><max>$domain_max</max></id_range></domains>"

cat >"$work/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- armtwin's domain rules (docs/security.md), made by scripts/make-pki.sh. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domain_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>$data_protection</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$work/governance.xml" "$work/governance.p7s"

# topics WORD...: <topic> elements, "armtwin/WORD" each.
topics() { local t; for t in "$@"; do printf '<topic>armtwin/%s</topic>' "$t"; done; }

# role NAME "PUBLISHED TOPICS" "SUBSCRIBED TOPICS"
role() {
  local name="$1" publish="$2" subscribe="$3" out="$work/$1"
  mkdir -p "$out"
  new_key "$out/key.pem"
  openssl req -new -key "$out/key.pem" -subj "/O=armtwin/CN=armtwin $name" -out "$out/cert.csr" 2>/dev/null
  openssl x509 -req -in "$out/cert.csr" -CA "$work/ca.pem" -CAkey "$ca_key" -CAcreateserial \
    -CAserial "$ca_serial" -sha256 -days "$days" -out "$out/cert.pem" 2>/dev/null
  rm -f "$out/cert.csr"
  local rules=""
  # shellcheck disable=SC2086
  [[ -n "$publish" ]] && rules+="<publish><topics>$(topics $publish)</topics></publish>"
  # shellcheck disable=SC2086
  [[ -n "$subscribe" ]] && rules+="<subscribe><topics>$(topics $subscribe)</topics></subscribe>"
  cat >"$out/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- What armtwin's $name role may do (docs/security.md), made by scripts/make-pki.sh. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="armtwin_$name">
      <subject_name>CN=armtwin $name,O=armtwin</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        $domain_xml
        $rules
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$out/permissions.xml" "$out/permissions.p7s"
}

# The roles: what each publishes, then what it subscribes to.
role twin "state status" "command reset disturbance status"
# The agent holds its scenario's disturbances on the twin itself.
role agent "command reset metrics disturbance reference" "state status"
role injector "disturbance" "state status"
role observer "" "state status metrics disturbance command reset reference"
# twin_view: what the page shows, and the form's disturbances, on one identity.
role viewer "disturbance" "state status metrics disturbance reference"

# The CA's key out of the work before it becomes DIR: into CADIR, 0700.
mkdir -p -m 0700 "$ca_dir"
chmod 0700 "$ca_dir"
mv "$ca_key" "$ca_dir/ca.key.new"
mv "$ca_dir/ca.key.new" "$ca_dir/ca.key"
[[ -f "$ca_serial" ]] && mv "$ca_serial" "$ca_dir/ca.srl"
cp "$work/ca.pem" "$ca_dir/ca.pem"
rmdir "$work/ca"

# Readable by the services that use them, the keys by their owner only.
chmod 0644 "$work/ca.pem" "$work"/governance.* "$work"/*/cert.pem "$work"/*/permissions.*
chmod 0755 "$work" "$work"/twin "$work"/agent "$work"/injector "$work"/observer "$work"/viewer
if (( renew )); then
  # Keep the old files beside, until the new are in place.
  old="$dir.old.$$"
  mv "$dir" "$old"
  mv "$work" "$dir"
  rm -rf "$old"
else
  rmdir "$dir" 2>/dev/null || true
  mv "$work" "$dir"
fi
trap - EXIT
echo "make-pki.sh: made the DDS Security files of domains $domain_min-$domain_max in '$dir'" \
  "(roles twin, agent, injector, observer, viewer; valid until $not_after UTC); the CA's key is in '$ca_dir'"
