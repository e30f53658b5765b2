#pragma once
// The frame around every railsan state file (internal to common/checkpoint): a 24-byte header — an
// 8-byte magic, the schema version, a reserved word and the payload length, little-endian — then
// the serialized Protobuf message, then the FNV-1a 64 of the payload. Files are written to a
// temporary name and renamed, so a crash mid-write never leaves half a file under the real name.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "checkpoint/checkpoint_error.h"

namespace google::protobuf {
class MessageLite;
}

namespace railsan::checkpoint::framing {

// A kind of file: its magic (8 bytes) and what errors call it.
struct FileKind {
  std::string_view magic;
  std::string_view what;
};
// Every kind railsan writes, so that a file of one kind passed for another is named as such.
inline constexpr FileKind kCheckpointFile{"RSCKPT\r\n", "checkpoint"};
inline constexpr FileKind kReplayFile{"RSRPLY\r\n", "replay snapshot"};
inline constexpr FileKind kServerStateFile{"RSSTAT\r\n", "server state"};

// Header + payload + checksum, to `file`.tmp renamed over `file`; throws CheckpointError.
void write_framed(const std::filesystem::path& file, const FileKind& kind, std::uint32_t schema_version,
                  const google::protobuf::MessageLite& message);
// Reads and checks the frame; returns the payload. Throws CheckpointError naming the file when it
// is missing, over 2 GiB, of another kind, truncated, of another schema version or corrupt.
std::string read_framed(const std::filesystem::path& file, const FileKind& kind, std::uint32_t schema_version);
// The same for a kind read in several versions, oldest to newest; *version gets the file's.
std::string read_framed(const std::filesystem::path& file, const FileKind& kind, std::uint32_t oldest,
                        std::uint32_t newest, std::uint32_t* version);

std::uint64_t fnv1a(const std::string& bytes);
// `bytes` little-endian bytes of v appended to out; read back from in[at...].
void put_le(std::string& out, std::uint64_t v, int bytes);
std::uint64_t get_le(const std::string& in, std::size_t at, int bytes);

}  // namespace railsan::checkpoint::framing
