#!/usr/bin/env bash
# Makes a private CA and the certificates of a neurosym deployment with zenoh TLS + mTLS:
#   make-certs.sh OUT_DIR [ROUTER_SAN]
# OUT_DIR gets ca.pem / ca-key.pem and, for each of neurosym-router, neurosym-server,
# neurosym-client, NAME.pem / NAME-key.pem (the certificate's common name is NAME: the router's
# access control matches servers and planners by it, see deploy/zenohd-secure.json5).
# ROUTER_SAN: the router certificate's subjectAltName (default DNS:localhost,IP:127.0.0.1);
# clients check it against the address they connect to.
# Keys are 2048-bit RSA (PKCS#8), certificates valid 365 days. Keep ca-key.pem offline.
set -euo pipefail
out="${1:?usage: make-certs.sh OUT_DIR [ROUTER_SAN]}"
san="${2:-DNS:localhost,IP:127.0.0.1}"
mkdir -p "$out"
cd "$out"
openssl req -x509 -newkey rsa:2048 -nodes -days 365 -subj "/CN=neurosym-ca" \
  -keyout ca-key.pem -out ca.pem -addext "basicConstraints=critical,CA:TRUE" \
  -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
issue() {
  local name="$1" ext="$2"
  openssl req -newkey rsa:2048 -nodes -subj "/CN=$name" -keyout "$name-key.pem" \
    -out "$name.csr" 2>/dev/null
  printf '%s\n' "$ext" >"$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 365 \
    -out "$name.pem" -extfile "$name.ext" 2>/dev/null
  rm -f "$name.csr" "$name.ext"
}
issue neurosym-router "subjectAltName=$san
extendedKeyUsage=serverAuth,clientAuth
basicConstraints=CA:FALSE"
for name in neurosym-server neurosym-client; do
  issue "$name" "subjectAltName=DNS:$name
extendedKeyUsage=clientAuth
basicConstraints=CA:FALSE"
done
rm -f ca.srl
chmod 600 ./*-key.pem
echo "certificates in $out: ca.pem neurosym-{router,server,client}.pem (+ -key.pem)"
