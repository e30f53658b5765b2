#include "checkpoint/framing.h"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <google/protobuf/message_lite.h>

#include "protocol/codec.h"

namespace railsan::checkpoint::framing {
namespace {
namespace fs = std::filesystem;

constexpr std::size_t kHeaderBytes = 24;
constexpr std::size_t kTrailerBytes = 8;
constexpr std::array<FileKind, 3> kAllKinds{kCheckpointFile, kReplayFile, kServerStateFile};
static_assert(kCheckpointFile.magic.size() == 8 && kReplayFile.magic.size() == 8 && kServerStateFile.magic.size() == 8);

bool starts_with_magic(const std::string& data, const FileKind& kind) {
  return data.size() >= 8 && std::string_view(data).substr(0, 8) == kind.magic;
}
}  // namespace

std::uint64_t fnv1a(const std::string& bytes) {
  return protocol::fnv1a64({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::uint64_t get_le(const std::string& in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  return v;
}

void write_framed(const fs::path& file, const FileKind& kind, std::uint32_t schema_version,
                  const google::protobuf::MessageLite& message) {
  std::string payload;
  if (!message.SerializeToString(&payload)) {
    throw CheckpointError(fmt::format("cannot serialize the {} for {}", kind.what, file.string()));
  }
  std::string data(kind.magic);
  put_le(data, schema_version, 4);
  put_le(data, 0, 4);
  put_le(data, payload.size(), 8);
  data += payload;
  put_le(data, fnv1a(payload), 8);

  std::error_code ec;
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.flush();
    if (!out) {
      const int error = errno;
      fs::remove(tmp, ec);
      throw CheckpointError(fmt::format("cannot write the {} {}: {}", kind.what, tmp.string(), std::strerror(error)));
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw CheckpointError(fmt::format("cannot move the {} into place at {}: {}", kind.what, file.string(), why));
  }
}

std::string read_framed(const fs::path& file, const FileKind& kind, std::uint32_t schema_version) {
  return read_framed(file, kind, schema_version, schema_version, nullptr);
}

std::string read_framed(const fs::path& file, const FileKind& kind, std::uint32_t oldest, std::uint32_t newest,
                        std::uint32_t* version) {
  const std::string_view what = kind.what;
  // Protobuf reads messages of at most 2 GiB: a larger file is refused before it is read.
  constexpr std::uintmax_t kMaxBytes = (std::uintmax_t{1} << 31) + kHeaderBytes + kTrailerBytes;
  std::error_code size_error;
  const std::uintmax_t size = fs::file_size(file, size_error);
  if (!size_error && size > kMaxBytes) {
    throw CheckpointError(fmt::format("{} is {} bytes; a {} holds at most 2 GiB", file.string(), size, what));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CheckpointError(fmt::format("cannot read the {} {}: {}", what, file.string(), std::strerror(errno)));
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!starts_with_magic(data, kind)) {
    std::string why;
    if (data.size() < 8) why = fmt::format(" (only {} bytes)", data.size());
    for (const FileKind& other : kAllKinds) {
      if (starts_with_magic(data, other)) why = fmt::format(" (it is a {})", other.what);
    }
    throw CheckpointError(fmt::format("{} is not a railsan {}{}", file.string(), what, why));
  }
  if (data.size() < kHeaderBytes + kTrailerBytes) {
    throw CheckpointError(fmt::format("{} is truncated: {} bytes, shorter than the {}-byte frame of a {}", file.string(),
                                      data.size(), kHeaderBytes + kTrailerBytes, what));
  }
  const auto schema = static_cast<std::uint32_t>(get_le(data, 8, 4));
  if (schema < oldest || schema > newest) {
    throw CheckpointError(fmt::format("{} has schema version {}; this railsan reads version {}", file.string(), schema,
                                      oldest == newest ? fmt::format("{}", oldest) : fmt::format("{} to {}", oldest, newest)));
  }
  if (version != nullptr) *version = schema;
  const std::uint64_t length = get_le(data, 16, 8);
  const std::uint64_t holds = data.size() - kHeaderBytes - kTrailerBytes;
  if (length != holds) {
    throw CheckpointError(fmt::format("{} is {}: its header announces {} bytes of payload, the file holds {}", file.string(),
                                      length > holds ? "truncated" : "damaged (extra bytes)", length, holds));
  }
  std::string payload = data.substr(kHeaderBytes, length);
  if (fnv1a(payload) != get_le(data, kHeaderBytes + length, 8)) {
    throw CheckpointError(fmt::format("{} is corrupt: the payload does not match its checksum", file.string()));
  }
  return payload;
}

}  // namespace railsan::checkpoint::framing
