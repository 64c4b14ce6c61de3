# The TLS variant of deploy/compose.yaml: the router accepts only mutual TLS with user/password
# and access control (deploy/zenohd-secure.json5); replicas connect with
# deploy/zenoh-server-secure.json5. Certificates are mounted from NEUROSYM_TLS_DIR, the
# credentials are compose secrets (files, never on a command line):
#
#   deploy/tls/make-certs.sh "$NEUROSYM_TLS_DIR" DNS:zenohd,DNS:localhost,IP:127.0.0.1
#   chown 10001:10001 "$NEUROSYM_TLS_DIR"/*-key.pem          # the images' user reads its key
#   printf 'neurosym-server:%s\nplanner:%s\nmonitor:%s\n' ... >"$NEUROSYM_SECRETS_DIR/credentials.txt"
#   printf '%s' "$SERVER_PASSWORD" >"$NEUROSYM_SECRETS_DIR/server-password"
#   docker-compose -f deploy/compose.yaml -f deploy/compose.tls.yaml up -d
#
# A planner on the host: -c deploy/zenoh-client-secure.json5 -e tls/127.0.0.1:7448 with the
# client certificate paths as --cfg and its password in NEUROSYM_ZENOH_PASSWORD_FILE.
version: "2.4"

x-tls: &tls
  - ${NEUROSYM_TLS_DIR:?set NEUROSYM_TLS_DIR}:/etc/neurosym/tls:ro

services:
  zenohd:
    command: ["-c", "/etc/neurosym/zenohd-secure.json5",
              "--cfg", "transport/auth/usrpwd/dictionary_file:\"/run/secrets/zenoh_credentials\""]
    # (The TCP port of compose.yaml stays published; the secure router does not listen on it.)
    ports:
      - "${NEUROSYM_ROUTER_TLS_PUBLISH:-127.0.0.1:7448}:7448"
    volumes: *tls
    secrets: [zenoh_credentials]

  server-1: &secure-server
    command: ["-c", "/etc/neurosym/zenoh-server-secure.json5", "-e", "tls/zenohd:7448"]
    environment:
      NEUROSYM_ZENOH_PASSWORD_FILE: /run/secrets/zenoh_server_password
    volumes: *tls
    secrets: [zenoh_server_password]
  server-2: *secure-server

secrets:
  zenoh_credentials:
    file: ${NEUROSYM_SECRETS_DIR:?set NEUROSYM_SECRETS_DIR}/credentials.txt
  zenoh_server_password:
    file: ${NEUROSYM_SECRETS_DIR:?set NEUROSYM_SECRETS_DIR}/server-password
