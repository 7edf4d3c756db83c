#include "core/checkpoint.hpp"

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>

namespace ddsrl::core {
namespace {
constexpr char kMagic[8] = {'d', 'd', 's', 'r', 'l', 'c', 'k', 'p'};
constexpr std::uint32_t kVersion = 1;
}  // namespace

void write_checkpoint_header(std::ostream& out, const std::string& metadata) {
  out.write(kMagic, sizeof kMagic);
  const std::uint32_t version = kVersion, size = static_cast<std::uint32_t>(metadata.size());
  out.write(reinterpret_cast<const char*>(&version), sizeof version);
  out.write(reinterpret_cast<const char*>(&size), sizeof size);
  out.write(metadata.data(), static_cast<std::streamsize>(metadata.size()));
}

std::string read_checkpoint_header(std::istream& in) {
  char magic[sizeof kMagic];
  if (!in.read(magic, sizeof magic) || std::string(magic, sizeof magic) != std::string(kMagic, sizeof kMagic)) {
    throw std::runtime_error("not a ddsrl checkpoint");
  }
  std::uint32_t version = 0, size = 0;
  if (!in.read(reinterpret_cast<char*>(&version), sizeof version) ||
      !in.read(reinterpret_cast<char*>(&size), sizeof size)) {
    throw std::runtime_error("checkpoint truncated");
  }
  if (version != kVersion) throw std::runtime_error("checkpoint version " + std::to_string(version) + " is not supported");
  if (size > (1u << 24)) throw std::runtime_error("checkpoint metadata is implausibly large");
  std::string metadata(size, '\0');
  if (!in.read(metadata.data(), size)) throw std::runtime_error("checkpoint truncated");
  return metadata;
}

}  // namespace ddsrl::core
