// Client ids are replaced by a keyed hash before anything else sees them.
#include <climits>
#include <stdexcept>

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include "wifi/wifi.h"

namespace railsan::wifi {

std::string anonymize(std::string_view raw_id, std::string_view salt) {
  if (salt.size() > static_cast<std::size_t>(INT_MAX)) throw std::invalid_argument("anonymize: the salt is too long");
  // OpenSSL wants a non-null key pointer even for an empty key.
  static const unsigned char no_bytes = 0;
  const auto* key = salt.empty() ? &no_bytes : reinterpret_cast<const unsigned char*>(salt.data());
  const auto* data = raw_id.empty() ? &no_bytes : reinterpret_cast<const unsigned char*>(raw_id.data());
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int digest_len = 0;
  if (HMAC(EVP_sha256(), key, static_cast<int>(salt.size()), data, raw_id.size(), digest, &digest_len) == nullptr ||
      digest_len < 16) {
    // Never name the id: this message may end up in a log.
    throw std::runtime_error("anonymize: HMAC-SHA256 failed in OpenSSL");
  }
  // 16 bytes (128 bits) are plenty to keep the ids of a day's crowd apart and keep them short.
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(32, '0');
  for (int i = 0; i < 16; ++i) {
    out[static_cast<std::size_t>(2 * i)] = kHex[digest[i] >> 4];
    out[static_cast<std::size_t>(2 * i + 1)] = kHex[digest[i] & 0x0f];
  }
  return out;
}

}  // namespace railsan::wifi
