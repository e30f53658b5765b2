# The deployment with DDS-Security (docs/security.md): every railsan process authenticates with its
# own certificate, may write and read only what its signed permissions allow, and every topic is
# encrypted. Make the folder once on the host, then add this file:
#
#   deploy/security/make-pki.sh /srv/railsan-pki --agents 4
#   RAILSAN_PKI=/srv/railsan-pki RAILSAN_AGENTS=4 docker-compose -f deploy/docker-compose.yml \
#     -f deploy/docker-compose.secure.yml -p railsan up --scale agent=4
#
# The folder is mounted read-only at /pki in every container; each process uses its own identity
# there (server, wifi, dashboard, agent-<id>). The server, wifi and dashboard containers get only
# their own identity; the agent replicas are one service, so each sees every agent identity (never
# the CA keys, which a tmpfs hides). On the robots of a real fleet give each host only its own identity folder and the
# CA certificates (docs/security.md).
version: "2.4"

services:
  server:
    environment:
      RAILSAN_SECURITY: /pki
    volumes:
      - ${RAILSAN_PKI:?set RAILSAN_PKI to the folder made by deploy/security/make-pki.sh}/identity_ca.pem:/pki/identity_ca.pem:ro
      - ${RAILSAN_PKI}/permissions_ca.pem:/pki/permissions_ca.pem:ro
      - ${RAILSAN_PKI}/governance.p7s:/pki/governance.p7s:ro
      - ${RAILSAN_PKI}/server:/pki/server:ro
  wifi:
    environment:
      RAILSAN_SECURITY: /pki
    volumes:
      - ${RAILSAN_PKI}/identity_ca.pem:/pki/identity_ca.pem:ro
      - ${RAILSAN_PKI}/permissions_ca.pem:/pki/permissions_ca.pem:ro
      - ${RAILSAN_PKI}/governance.p7s:/pki/governance.p7s:ro
      - ${RAILSAN_PKI}/wifi:/pki/wifi:ro
  dashboard:
    environment:
      RAILSAN_SECURITY: /pki
    volumes:
      - ${RAILSAN_PKI}/identity_ca.pem:/pki/identity_ca.pem:ro
      - ${RAILSAN_PKI}/permissions_ca.pem:/pki/permissions_ca.pem:ro
      - ${RAILSAN_PKI}/governance.p7s:/pki/governance.p7s:ro
      - ${RAILSAN_PKI}/dashboard:/pki/dashboard:ro
  agent:
    environment:
      RAILSAN_SECURITY: /pki
    volumes:
      - ${RAILSAN_PKI}:/pki-all:ro
    tmpfs:
      - /pki-all/private   # hides the CA keys
    # The replicas share one service definition, so they see every agent's folder; /pki links them.
    entrypoint: ["sh", "-c", "mkdir -p /pki && for f in identity_ca.pem permissions_ca.pem governance.p7s; do ln -sf /pki-all/$$f /pki/$$f; done && for d in /pki-all/agent-*; do ln -sfn $$d /pki/$${d##*/}; done && exec railsan-entrypoint agent $${RAILSAN_AGENT_ARGS:-}"]
