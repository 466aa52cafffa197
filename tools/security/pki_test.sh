#!/usr/bin/env bash
# Test of make_pki.sh (CTest pki_test): every certificate verifies against the deployment CA with
# the service's subject, the signed governance and permissions verify and carry their XML,
# a certificate from a foreign CA and a tampered permissions file fail, keys are private, a bad
# service name is refused, and a re-run keeps the CA.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$here/make_pki.sh" "$tmp/pki" alpha beta > /dev/null
for s in alpha beta; do
  openssl verify -CAfile "$tmp/pki/ca.cert.pem" "$tmp/pki/$s.cert.pem" > /dev/null || fail "$s's certificate does not verify"
  subject=$(openssl x509 -in "$tmp/pki/$s.cert.pem" -noout -subject -nameopt RFC2253)
  [ "$subject" = "subject=CN=$s,O=vsearch" ] || fail "$s's subject is '$subject'"
  grep -q "<subject_name>CN=$s,O=vsearch</subject_name>" "$tmp/pki/permissions/$s.xml" || fail "$s's grant names another subject"
  openssl smime -verify -in "$tmp/pki/permissions/$s.p7s" -CAfile "$tmp/pki/ca.cert.pem" -text -out "$tmp/$s.out" 2> /dev/null \
    || fail "$s's permissions signature does not verify"
  diff -q <(tr -d '\r' < "$tmp/$s.out") "$tmp/pki/permissions/$s.xml" > /dev/null || fail "$s's signed permissions differ from the XML"
  [ "$(stat -c %a "$tmp/pki/$s.key.pem")" = 600 ] || fail "$s's key is not private"
done
openssl smime -verify -in "$tmp/pki/governance.p7s" -CAfile "$tmp/pki/ca.cert.pem" -text -out "$tmp/gov.out" 2> /dev/null \
  || fail "the governance signature does not verify"
grep -q "<allow_unauthenticated_participants>false" "$tmp/gov.out" || fail "the governance lets strangers in"
# A stranger: its own CA, its own certificate; the deployment CA does not accept it.
"$here/make_pki.sh" "$tmp/stranger" alpha > /dev/null
if openssl verify -CAfile "$tmp/pki/ca.cert.pem" "$tmp/stranger/alpha.cert.pem" > /dev/null 2>&1; then
  fail "a foreign CA's certificate verifies against the deployment CA"
fi
# Tampered permissions (a grant widened by hand) fail.
sed 's/<default>DENY</<default>ALLOW</' "$tmp/pki/permissions/alpha.p7s" > "$tmp/tampered.p7s"
if openssl smime -verify -in "$tmp/tampered.p7s" -CAfile "$tmp/pki/ca.cert.pem" -text > /dev/null 2>&1; then
  fail "tampered permissions verify"
fi
# A bad service name is refused; a re-run keeps the CA.
if "$here/make_pki.sh" "$tmp/pki" "bad name" > /dev/null 2>&1; then fail "a bad service name was accepted"; fi
before=$(openssl x509 -in "$tmp/pki/ca.cert.pem" -noout -fingerprint)
"$here/make_pki.sh" "$tmp/pki" alpha > /dev/null
[ "$before" = "$(openssl x509 -in "$tmp/pki/ca.cert.pem" -noout -fingerprint)" ] || fail "a re-run replaced the CA"
openssl verify -CAfile "$tmp/pki/ca.cert.pem" "$tmp/pki/beta.cert.pem" > /dev/null || fail "beta no longer verifies after a re-run"
echo "pki_test: all checks passed"
