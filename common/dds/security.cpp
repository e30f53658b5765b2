#include "dds/security.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

namespace railsan::dds {

namespace {

namespace fs = std::filesystem;

struct Free {
  void operator()(BIO* p) const { BIO_free_all(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
};
template <class T>
using Owned = std::unique_ptr<T, Free>;

// OpenSSL's reasons for the last failure, oldest first, and its error queue emptied.
std::string openssl_reason() {
  std::string out;
  while (unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? "no reason given" : out;
}

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw std::runtime_error(fmt::format("DDS-Security: {}: {}", file.string(), what));
}

Owned<BIO> open(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    fail(file, "missing (make it with deploy/security/make-pki.sh, or check --security and the identity)");
  }
  Owned<BIO> bio(BIO_new_file(file.c_str(), "rb"));
  if (!bio) fail(file, "cannot be opened: " + openssl_reason());
  return bio;
}

Owned<X509> read_certificate(const fs::path& file) {
  Owned<BIO> bio = open(file);
  Owned<X509> cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(file, "not a PEM certificate: " + openssl_reason());
  return cert;
}

Owned<X509_STORE> store_of(X509* ca) {
  Owned<X509_STORE> store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) throw std::runtime_error("DDS-Security: " + openssl_reason());
  return store;
}

// The signed document's text, after checking its S/MIME signature against the CA.
std::string verified_document(const fs::path& file, X509_STORE* ca, const fs::path& ca_file) {
  Owned<BIO> in = open(file);
  BIO* content = nullptr;
  Owned<PKCS7> p7(SMIME_read_PKCS7(in.get(), &content));
  Owned<BIO> content_owned(content);
  if (!p7) fail(file, "not an S/MIME signed document: " + openssl_reason());
  Owned<BIO> out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, ca, content, out.get(), PKCS7_TEXT) != 1) {
    fail(file, fmt::format("its signature does not verify against {} (edited after signing, or signed by another CA): {}",
                           ca_file.string(), openssl_reason()));
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string file_uri(const fs::path& p) { return "file://" + fs::absolute(p).lexically_normal().string(); }

}  // namespace

void check_security_files(const Security& s) {
  if (!s.enabled()) return;
  const fs::path dir(s.dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error(fmt::format("DDS-Security: --security {}: not a directory (make it with "
                                         "deploy/security/make-pki.sh)", s.dir));
  }
  if (s.identity.empty() || s.identity.find('/') != std::string::npos || s.identity.front() == '.') {
    throw std::runtime_error(fmt::format("DDS-Security: identity '{}' is not a name", s.identity));
  }
  const fs::path mine = dir / s.identity;
  if (!fs::is_directory(mine, ec)) {
    throw std::runtime_error(fmt::format("DDS-Security: {} has no identity '{}' (no folder {}; make-pki.sh --agents N "
                                         "makes agent-0 .. agent-<N-1>)", s.dir, s.identity, mine.string()));
  }
  ERR_clear_error();
  const Owned<X509> identity_ca = read_certificate(dir / "identity_ca.pem");
  const Owned<X509> permissions_ca = read_certificate(dir / "permissions_ca.pem");
  const Owned<X509> cert = read_certificate(mine / "cert.pem");

  const Owned<X509_STORE> identity_store = store_of(identity_ca.get());
  Owned<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), identity_store.get(), cert.get(), nullptr) != 1) {
    throw std::runtime_error("DDS-Security: " + openssl_reason());
  }
  if (X509_verify_cert(ctx.get()) != 1) {
    fail(mine / "cert.pem", fmt::format("not a valid certificate of {}: {}", (dir / "identity_ca.pem").string(),
                                        X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()))));
  }
  {
    Owned<BIO> bio = open(mine / "key.pem");
    Owned<EVP_PKEY> key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail(mine / "key.pem", "not a PEM private key (or one with a password): " + openssl_reason());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      fail(mine / "key.pem", fmt::format("not the key of {}", (mine / "cert.pem").string()));
    }
  }
  const Owned<X509_STORE> permissions_store = store_of(permissions_ca.get());
  const std::string governance = verified_document(dir / "governance.p7s", permissions_store.get(), dir / "permissions_ca.pem");
  if (governance.find("<domain_access_rules>") == std::string::npos) {
    fail(dir / "governance.p7s", "signed, but not a DDS-Security governance document");
  }
  const std::string permissions = verified_document(mine / "permissions.p7s", permissions_store.get(), dir / "permissions_ca.pem");
  const std::string subject = fmt::format("<subject_name>CN={},", s.identity);
  if (permissions.find(subject) == std::string::npos) {
    fail(mine / "permissions.p7s", fmt::format("signed, but grants nothing to CN={}", s.identity));
  }
  ERR_clear_error();
}

void apply_security(const Security& s, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  if (!s.enabled()) return;
  const fs::path dir(s.dir), mine = fs::path(s.dir) / s.identity;
  auto& props = qos.properties().properties();
  auto set = [&props](const std::string& name, const std::string& value) { props.emplace_back(name, value); };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(dir / "identity_ca.pem"));
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(mine / "cert.pem"));
  set("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(mine / "key.pem"));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(dir / "permissions_ca.pem"));
  set("dds.sec.access.builtin.Access-Permissions.governance", file_uri(dir / "governance.p7s"));
  set("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(mine / "permissions.p7s"));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace railsan::dds
