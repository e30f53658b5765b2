#pragma once
// DDS-Security for a railsan participant (docs/security.md): authentication with the project's
// identity CA (PKI-DH), access control by signed governance and permissions, and AES-GCM
// encryption of every railsan topic. The files come from deploy/security/make-pki.sh:
//   DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/governance.p7s and, per identity,
//   DIR/<identity>/{cert.pem, key.pem, permissions.p7s}.
#include <string>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace railsan::dds {

struct Security {
  std::string dir;       // empty: no security
  std::string identity;  // server, wifi, agent-<id>
  bool enabled() const { return !dir.empty(); }
};

// The identity of an agent process.
inline std::string agent_identity(unsigned agent_id) { return "agent-" + std::to_string(agent_id); }

// Checks an identity's files before Fast DDS sees them, so that a broken one is named: each file
// exists and parses, the certificate chains to the identity CA and is in its validity period, the
// key is the certificate's, the governance and the permissions verify against the permissions CA
// (an edit after signing fails here), and the permissions grant this identity. Throws
// std::runtime_error naming the file and what is wrong with it.
void check_security_files(const Security& security);

// Sets the participant properties of the three builtin plugins (after check_security_files).
void apply_security(const Security& security, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace railsan::dds
