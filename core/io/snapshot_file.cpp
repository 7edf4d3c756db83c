#include "core/io/snapshot_file.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "core/io/atomic_file.hpp"

namespace ddsrl::core::io {
namespace {

constexpr char kMagic[8] = {'D', 'D', 'S', 'R', 'L', 'S', 'N', 'P'};
constexpr char kTrailerMagic[8] = {'D', 'D', 'S', 'R', 'L', 'E', 'N', 'D'};
// The first bytes of the files ddsrl wrote before this format (policy files, networks, tables).
constexpr char kOldPolicyMagic[8] = {'d', 'd', 's', 'r', 'l', 'c', 'k', 'p'};
constexpr std::size_t kMaxKind = 32, kMaxName = 64;
constexpr std::size_t kTrailerSize = 8 + 4 + 8 + 4;

bool valid_kind(std::string_view k) {
  return !k.empty() && k.size() <= kMaxKind && std::all_of(k.begin(), k.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

bool valid_name(std::string_view n) {
  return !n.empty() && n.size() <= kMaxName && std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.' || c == '/';
  });
}

std::span<const std::uint8_t> as_bytes(const char (&magic)[8]) {
  return {reinterpret_cast<const std::uint8_t*>(magic), 8};
}

std::string hex(std::uint32_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x";
  for (int i = 7; i >= 0; --i) s += digits[(v >> (4 * i)) & 0xf];
  return s;
}

// The trailer's checksum: over its own first fields, then every crc before it.
std::uint32_t trailer_crc(std::span<const std::uint8_t> trailer_fields, const std::vector<std::uint32_t>& crcs) {
  Writer w;
  for (std::uint32_t c : crcs) w.u32(c);
  return crc32(w.bytes(), crc32(trailer_fields));
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  uLong c = crc;
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const std::size_t n = std::min<std::size_t>(left, 1u << 30);
    c = ::crc32(c, p, static_cast<uInt>(n));
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

// ---- Writing. ----

SnapshotBuilder::SnapshotBuilder(std::string_view kind) {
  if (!valid_kind(kind)) throw std::invalid_argument("snapshot kind '" + std::string(kind) + "': 1 to 32 of [a-z0-9_-]");
  out_.raw(as_bytes(kMagic));
  out_.u32(kSnapshotFormatVersion);
  out_.string(kind);
  const std::uint32_t crc = crc32(out_.bytes());
  out_.u32(crc);
  crcs_.push_back(crc);
}

Writer& SnapshotBuilder::section(std::string_view name) {
  if (finished_) throw std::logic_error("snapshot builder: section() after finish()");
  if (!valid_name(name)) throw std::invalid_argument("snapshot section name '" + std::string(name) + "': 1 to 64 of [A-Za-z0-9._/-]");
  if (std::find(names_.begin(), names_.end(), name) != names_.end()) {
    throw std::invalid_argument("snapshot section '" + std::string(name) + "' written twice");
  }
  close_section();
  names_.emplace_back(name);
  open_ = out_.size();
  out_.string(name);
  out_.u64(0);  // the payload length, patched by close_section()
  return out_;
}

void SnapshotBuilder::close_section() {
  if (open_ == 0) return;
  const std::size_t length_at = open_ + 8 + names_.back().size();
  out_.patch_u64(length_at, out_.size() - (length_at + 8));
  const std::uint32_t crc = crc32(out_.bytes().subspan(open_));
  out_.u32(crc);
  crcs_.push_back(crc);
  open_ = 0;
}

std::vector<std::uint8_t> SnapshotBuilder::finish() {
  if (finished_) throw std::logic_error("snapshot builder: finish() twice");
  close_section();
  finished_ = true;
  const std::size_t start = out_.size();
  out_.raw(as_bytes(kTrailerMagic));
  out_.u32(static_cast<std::uint32_t>(names_.size()));
  out_.u64(start + kTrailerSize);
  out_.u32(trailer_crc(out_.bytes().subspan(start), crcs_));
  return out_.take();
}

// ---- Reading. ----

SnapshotFile SnapshotFile::parse(std::vector<std::uint8_t> bytes, std::string file, std::string_view expected_kind) {
  SnapshotFile f;
  f.bytes_ = std::move(bytes);
  f.file_ = std::move(file);
  const std::span<const std::uint8_t> all = f.bytes_;
  const auto error = [&f](const std::string& section, const std::string& reason) {
    return FormatError(f.file_, section, reason);
  };

  // Header.
  if (all.empty()) throw error("", "empty file (0 bytes): not a snapshot");
  if (all.size() < 8 || std::memcmp(all.data(), kMagic, 8) != 0) {
    if (all.size() >= 8 && std::memcmp(all.data(), kOldPolicyMagic, 8) == 0) {
      throw error("", "a policy file of the format before snapshot files (no checksums); this build reads only "
                      "snapshot files: train it again");
    }
    throw error("", "not a ddsrl snapshot file (its first 8 bytes are not \"DDSRLSNP\")");
  }
  Reader header(all, f.file_, "header");
  header.raw("magic", 8);
  const std::uint32_t version = header.u32("format version");
  const std::string kind = header.string("kind", kMaxKind);
  const std::uint32_t computed = crc32(all.first(header.offset()));
  const std::uint32_t stored = header.u32("header checksum");
  if (stored != computed) {
    throw error("header", "checksum mismatch (stored " + hex(stored) + ", computed " + hex(computed) + "): corrupt");
  }
  if (version != kSnapshotFormatVersion) {
    throw error("header", "format version " + std::to_string(version) + "; this build reads version " +
                              std::to_string(kSnapshotFormatVersion));
  }
  if (!valid_kind(kind)) throw error("header", "invalid kind '" + kind + "'");
  if (!expected_kind.empty() && kind != expected_kind) {
    throw error("header", "a '" + kind + "' file where a '" + std::string(expected_kind) + "' file is expected");
  }
  f.kind_ = kind;
  std::vector<std::uint32_t> crcs = {stored};

  // Sections, up to the trailer.
  std::size_t at = header.offset();
  for (;;) {
    const std::string after = f.sections_.empty() ? "after the header" : "after section '" + f.sections_.back().name + "'";
    if (at == all.size()) throw error("", "truncated: the file ends " + after + ", without its trailer");
    if (all.size() - at >= 8 && std::memcmp(all.data() + at, kTrailerMagic, 8) == 0) break;
    const std::string label = "#" + std::to_string(f.sections_.size() + 1) + " (" + after + ")";
    Reader r(all.subspan(at), f.file_, label);
    const std::string name = r.string("name", kMaxName);
    if (!valid_name(name)) throw error(label, "invalid section name (corrupt)");
    const std::uint64_t length = r.u64("payload length");
    if (length > r.remaining() || r.remaining() - length < 4) {
      throw error(name, "payload length " + std::to_string(length) + " with " + std::to_string(r.remaining()) +
                            " bytes left in the file: truncated or corrupt");
    }
    const std::size_t payload = at + r.offset();
    r.raw("payload", static_cast<std::size_t>(length));
    const std::uint32_t section_computed = crc32(all.subspan(at, r.offset()));
    const std::uint32_t section_stored = r.u32("checksum");
    if (section_stored != section_computed) {
      throw error(name, "checksum mismatch (stored " + hex(section_stored) + ", computed " + hex(section_computed) +
                            "): the section is corrupt");
    }
    if (f.has(name)) throw error(name, "the section appears twice");
    f.sections_.push_back({name, payload, static_cast<std::size_t>(length)});
    crcs.push_back(section_stored);
    at += r.offset();
  }

  // Trailer: magic, section count, file length, checksum. A cut one is named in the file's
  // bytes (a Reader counts from its section's start).
  if (all.size() - at < kTrailerSize) {
    throw error("trailer", "truncated: it starts at byte " + std::to_string(at) + " and needs " +
                               std::to_string(kTrailerSize) + " bytes, the file ends " + std::to_string(all.size() - at) +
                               " bytes later (the file has " + std::to_string(all.size()) + ")");
  }
  Reader t(all.subspan(at), f.file_, "trailer");
  t.raw("magic", 8);
  const std::uint32_t count = t.u32("section count");
  const std::uint64_t length = t.u64("file length");
  const std::uint32_t trailer_computed = trailer_crc(all.subspan(at, t.offset()), crcs);
  const std::uint32_t trailer_stored = t.u32("checksum");
  if (trailer_stored != trailer_computed) {
    throw error("trailer", "checksum mismatch (stored " + hex(trailer_stored) + ", computed " + hex(trailer_computed) +
                               "): corrupt");
  }
  if (count != f.sections_.size()) {
    throw error("trailer", "counts " + std::to_string(count) + " sections, the file has " +
                               std::to_string(f.sections_.size()));
  }
  if (!t.at_end()) {  // in the file's bytes: a Reader counts from its section's start
    const std::size_t end = at + t.offset();
    throw error("trailer", std::to_string(all.size() - end) + " bytes after the trailer, which ends the file at byte " +
                               std::to_string(end) + " (the file has " + std::to_string(all.size()) + ")");
  }
  if (length != all.size()) {
    throw error("trailer", "says the file has " + std::to_string(length) + " bytes, it has " + std::to_string(all.size()));
  }
  return f;
}

SnapshotFile SnapshotFile::read(const std::filesystem::path& path, std::string_view expected_kind) {
  return parse(read_file(path), path.string(), expected_kind);
}

bool SnapshotFile::has(std::string_view name) const {
  return std::any_of(sections_.begin(), sections_.end(), [&](const Entry& e) { return e.name == name; });
}

std::vector<std::string> SnapshotFile::section_names() const {
  std::vector<std::string> names;
  for (const Entry& e : sections_) names.push_back(e.name);
  return names;
}

Reader SnapshotFile::section(std::string_view name) const {
  for (const Entry& e : sections_) {
    if (e.name == name) return Reader(std::span<const std::uint8_t>(bytes_).subspan(e.offset, e.size), file_, e.name);
  }
  throw FormatError(file_, std::string(name), "missing: the " + kind_ + " file has no such section");
}

}  // namespace ddsrl::core::io
