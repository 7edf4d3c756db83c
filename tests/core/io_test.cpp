// core/io: the encoding (fixed little-endian bytes, bounds), snapshot files (every truncation,
// every flipped byte, wrong magic, version, kind, huge lengths), atomic writes with the crash
// hook, and the store that falls back to the previous snapshot.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "allocation_limit.hpp"
#include "core/io/atomic_file.hpp"
#include "core/io/reader.hpp"
#include "core/io/rng_state.hpp"
#include "core/io/snapshot_file.hpp"
#include "core/io/snapshot_store.hpp"
#include "core/io/writer.hpp"

using namespace ddsrl::core::io;
namespace fs = std::filesystem;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// A fresh folder under the test's temporary directory.
fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("ddsrl_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::uint8_t> sample_file(const std::string& kind = "learner") {
  SnapshotBuilder b(kind);
  Writer& model = b.section("model");
  model.string("weights");
  for (int i = 0; i < 50; ++i) model.f32(0.5f * static_cast<float>(i));
  Writer& state = b.section("learner");
  state.u64(12345);
  state.doubles(std::vector<double>{1.0, 2.0, 3.0});
  b.section("empty");
  return b.finish();
}

}  // namespace

TEST(Encoding, FixedLittleEndianBytes) {
  Writer w;
  w.u32(0x01020304u);
  w.i64(-2);
  w.f32(1.0f);
  w.f64(-0.0);
  w.boolean(true);
  w.string("ab");
  const std::vector<std::uint8_t> expected = {
      4, 3, 2, 1,                                       // u32
      0xfe, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,   // i64 -2
      0x00, 0x00, 0x80, 0x3f,                           // 1.0f
      0, 0, 0, 0, 0, 0, 0, 0x80,                        // -0.0
      1,                                                // true
      2, 0, 0, 0, 0, 0, 0, 0, 'a', 'b'};                // string
  EXPECT_EQ(std::vector<std::uint8_t>(w.bytes().begin(), w.bytes().end()), expected);

  Reader r(w.bytes());
  EXPECT_EQ(r.u32("a"), 0x01020304u);
  EXPECT_EQ(r.i64("b"), -2);
  EXPECT_EQ(r.f32("c"), 1.0f);
  const double z = r.f64("d");
  EXPECT_TRUE(z == 0.0 && std::signbit(z));
  EXPECT_TRUE(r.boolean("e"));
  EXPECT_EQ(r.string("f", 10), "ab");
  EXPECT_TRUE(r.at_end());
  r.expect_end("everything");
}

TEST(Encoding, ArraysRoundTripBitForBit) {
  Writer w;
  const std::vector<float> f = {1.5f, -std::numeric_limits<float>::denorm_min(), 3e38f};
  const std::vector<double> d = {std::nextafter(1.0, 2.0)};
  const std::vector<std::uint64_t> u = {0, ~0ull};
  w.floats(f);
  w.doubles(d);
  w.u64s(u);
  w.i32s(std::vector<std::int32_t>{-7});
  Reader r(w.bytes());
  EXPECT_EQ(r.floats("f", 3), f);
  EXPECT_EQ(r.doubles("d", 1), d);
  EXPECT_EQ(r.u64s("u", 2), u);
  EXPECT_EQ(r.i32s("i", 1), std::vector<std::int32_t>{-7});
}

TEST(Encoding, ReadsPastTheEndNameTheFieldAndOffset) {
  Writer w;
  w.u32(7);
  Reader r(w.bytes(), "x.snap", "model");
  r.u32("first");
  try {
    r.u64("layer count");
    FAIL() << "read past the end";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), "x.snap");
    EXPECT_EQ(e.section(), "model");
    EXPECT_NE(e.reason().find("'layer count' at byte 4"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("truncated"), std::string::npos) << e.what();
  }
}

TEST(Encoding, HugeCountsFailBeforeAllocating) {
  // A 2^40 count in a 100-byte buffer: refused at once, nothing of that size allocated.
  Writer w;
  w.u64(std::uint64_t(1) << 40);
  for (int i = 0; i < 92; ++i) w.u8(0);
  ASSERT_EQ(w.size(), 100u);
  ddsrl::test::reset_largest_allocation();
  Reader r(w.bytes(), "f", "s");
  const std::string m = message_of([&] { r.floats("obs", std::size_t(1) << 50); });
  EXPECT_NE(m.find("count 1099511627776"), std::string::npos) << m;
  EXPECT_NE(m.find("only 92 bytes left"), std::string::npos) << m;
  if (ddsrl::test::allocations_tracked()) {
    EXPECT_LT(ddsrl::test::largest_allocation(), 4096u);
  }
  // Above the caller's maximum, whatever the bytes.
  Writer small;
  small.floats(std::vector<float>(10, 1.0f));
  Reader r2(small.bytes());
  EXPECT_NE(message_of([&] { r2.floats("obs", 4); }).find("exceeds the maximum 4"), std::string::npos);
  // Strings too.
  Reader r3(w.bytes());
  EXPECT_THROW(r3.string("name", std::size_t(1) << 50), FormatError);
}

TEST(Encoding, BadFlagsAndNonFiniteValues) {
  Writer w;
  w.u8(2);
  w.f32(std::nanf(""));
  w.f64(INFINITY);
  Reader r(w.bytes());
  EXPECT_NE(message_of([&] { r.boolean("flag"); }).find("0 or 1"), std::string::npos);
  r.u8("flag");
  EXPECT_NE(message_of([&] { r.finite_f32("x"); }).find("finite"), std::string::npos);
  r.f32("x");
  EXPECT_THROW(r.finite_f64("y"), FormatError);
  Writer trailing;
  trailing.u32(1);
  trailing.u8(9);
  Reader t(trailing.bytes());
  t.u32("a");
  EXPECT_NE(message_of([&] { t.expect_end("the model"); }).find("1 trailing bytes after the model"), std::string::npos);
}

TEST(Encoding, GeneratorStateContinuesTheSequence) {
  std::mt19937_64 rng(42);
  for (int i = 0; i < 1000; ++i) rng();
  Writer w;
  write_rng(w, rng);
  Reader r(w.bytes());
  std::mt19937_64 back = read_rng(r, "rng");
  EXPECT_TRUE(r.at_end());
  EXPECT_TRUE(back == rng);
  for (int i = 0; i < 2000; ++i) ASSERT_EQ(back(), rng());
  Writer short_state;
  short_state.u64s(std::vector<std::uint64_t>(5, 1));
  Reader bad(short_state.bytes());
  EXPECT_THROW(read_rng(bad, "rng"), FormatError);
}

TEST(SnapshotFile, RoundTrip) {
  const std::vector<std::uint8_t> bytes = sample_file();
  const SnapshotFile f = SnapshotFile::parse(bytes, "a.snap", "learner");
  EXPECT_EQ(f.kind(), "learner");
  EXPECT_EQ(f.section_names(), (std::vector<std::string>{"model", "learner", "empty"}));
  Reader model = f.section("model");
  EXPECT_EQ(model.string("name", 100), "weights");
  for (int i = 0; i < 50; ++i) EXPECT_EQ(model.f32("w"), 0.5f * static_cast<float>(i));
  model.expect_end("the model");
  Reader state = f.section("learner");
  EXPECT_EQ(state.u64("n"), 12345u);
  EXPECT_TRUE(f.section("empty").at_end());
  EXPECT_NE(message_of([&] { f.section("replay"); }).find("section 'replay': missing"), std::string::npos);
  // A section reader cannot read into the next section.
  Reader again = f.section("learner");
  again.u64("n");
  again.doubles("d", 3);
  EXPECT_THROW(again.u8("past"), FormatError);
}

TEST(SnapshotFile, BuilderRefusesBadNames) {
  EXPECT_THROW(SnapshotBuilder("Policy!"), std::invalid_argument);
  EXPECT_THROW(SnapshotBuilder(""), std::invalid_argument);
  SnapshotBuilder b("x");
  b.section("a");
  EXPECT_THROW(b.section("a"), std::invalid_argument);
  EXPECT_THROW(b.section("has space"), std::invalid_argument);
  EXPECT_THROW(b.section(std::string(65, 'a')), std::invalid_argument);
}

TEST(SnapshotFile, EveryTruncationFailsCleanly) {
  const std::vector<std::uint8_t> bytes = sample_file();
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(n));
    try {
      SnapshotFile::parse(cut, "cut.snap", "learner");
      FAIL() << "a file cut at byte " << n << " of " << bytes.size() << " parsed";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), "cut.snap");
      EXPECT_FALSE(e.reason().empty());
    }
  }
  // Cut exactly at a section boundary (the trailer missing): named as such.
  SnapshotBuilder one("learner");
  one.section("model").u32(1);
  std::vector<std::uint8_t> whole = one.finish();
  whole.resize(whole.size() - 24);  // the trailer is 24 bytes
  const std::string m = message_of([&] { SnapshotFile::parse(whole, "f", "learner"); });
  EXPECT_NE(m.find("ends after section 'model', without its trailer"), std::string::npos) << m;
}

TEST(SnapshotFile, EveryFlippedByteIsCaughtAndNamesItsSection) {
  const std::vector<std::uint8_t> bytes = sample_file();
  const SnapshotFile good = SnapshotFile::parse(bytes, "", "");
  // Where each section's payload lies, to check that a flip inside it names it.
  std::vector<std::pair<std::size_t, std::size_t>> payloads;  // [begin, end)
  std::size_t at = 0;
  for (const std::string& name : good.section_names()) {
    // The payload follows its name (8 + size) and its length (8).
    const std::string needle(name);
    const auto it = std::search(bytes.begin() + static_cast<long>(at), bytes.end(), needle.begin(), needle.end());
    const std::size_t begin = static_cast<std::size_t>(it - bytes.begin()) + name.size() + 8;
    const std::size_t size = good.section(name).remaining();
    payloads.push_back({begin, begin + size});
    at = begin + size;
  }
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (std::uint8_t bit : {0x01, 0x80}) {
      std::vector<std::uint8_t> flipped = bytes;
      flipped[i] ^= bit;
      try {
        SnapshotFile::parse(flipped, "flip.snap", "learner");
        FAIL() << "a flipped bit at byte " << i << " went unnoticed";
      } catch (const FormatError& e) {
        for (std::size_t s = 0; s < payloads.size(); ++s) {
          if (i >= payloads[s].first && i < payloads[s].second) {
            EXPECT_EQ(e.section(), good.section_names()[s]) << "byte " << i << ": " << e.what();
            EXPECT_NE(e.reason().find("checksum mismatch"), std::string::npos) << e.what();
          }
        }
      }
    }
  }
}

TEST(SnapshotFile, MagicVersionKindEmptyAndTrailingBytes) {
  const std::vector<std::uint8_t> bytes = sample_file();
  EXPECT_NE(message_of([] { SnapshotFile::parse({}, "e", ""); }).find("empty file"), std::string::npos);
  std::vector<std::uint8_t> other = bytes;
  other[0] = 'X';
  EXPECT_NE(message_of([&] { SnapshotFile::parse(other, "m", ""); }).find("not a ddsrl snapshot file"), std::string::npos);
  const std::string old = "ddsrlckp\x02\0\0\0";
  EXPECT_NE(message_of([&] {
              SnapshotFile::parse(std::vector<std::uint8_t>(old.begin(), old.end()), "old", "");
            }).find("format before snapshot files"),
            std::string::npos);
  EXPECT_NE(message_of([&] { SnapshotFile::parse(bytes, "k", "replay"); })
                .find("a 'learner' file where a 'replay' file is expected"),
            std::string::npos);
  // Another version, with a valid header checksum: named as a version, not as corruption.
  Writer h;
  h.raw({reinterpret_cast<const std::uint8_t*>("DDSRLSNP"), 8});
  h.u32(99);
  h.string("learner");
  h.u32(crc32(h.bytes()));
  EXPECT_NE(message_of([&] {
              SnapshotFile::parse(std::vector<std::uint8_t>(h.bytes().begin(), h.bytes().end()), "v", "");
            }).find("format version 99; this build reads version 1"),
            std::string::npos);
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(SnapshotFile::parse(longer, "t", ""), FormatError);
}

TEST(SnapshotFile, HugeSectionLengthFailsBeforeReading) {
  // A section whose length field says 2^40, checksums recomputed (a crafted file): refused as
  // longer than the file, nothing allocated.
  Writer w;
  w.raw({reinterpret_cast<const std::uint8_t*>("DDSRLSNP"), 8});
  w.u32(1);
  w.string("policy");
  w.u32(crc32(w.bytes()));
  w.string("model");
  w.u64(std::uint64_t(1) << 40);
  while (w.size() < 100) w.u8(0);
  ddsrl::test::reset_largest_allocation();
  const std::string m = message_of([&] {
    SnapshotFile::parse(std::vector<std::uint8_t>(w.bytes().begin(), w.bytes().end()), "huge", "policy");
  });
  EXPECT_NE(m.find("section 'model': payload length 1099511627776"), std::string::npos) << m;
  if (ddsrl::test::allocations_tracked()) {
    EXPECT_LT(ddsrl::test::largest_allocation(), 4096u);
  }
}

TEST(AtomicFile, WritesReadsAndReplaces) {
  const fs::path dir = fresh_folder("atomic");
  const fs::path p = dir / "x.bin";
  const std::vector<std::uint8_t> a = {1, 2, 3}, b(100000, 7);
  write_file_atomic(p, a);
  EXPECT_EQ(read_file(p), a);
  write_file_atomic(p, b);
  EXPECT_EQ(read_file(p), b);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "x.bin") << "no temporary left";
  EXPECT_NE(message_of([&] { read_file(dir / "missing"); }).find("cannot be read"), std::string::npos);
  EXPECT_NE(message_of([&] { read_file(dir); }).find("not a regular file"), std::string::npos);
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);  // never opened for writing: a blocking open waits for good
  EXPECT_NE(message_of([&] { read_file(dir / "fifo"); }).find("not a regular file"), std::string::npos);
  EXPECT_NE(message_of([&] { read_file(p, 10); }).find("more than the 10 allowed"), std::string::npos);
  EXPECT_THROW(write_file_atomic(dir / "no" / "such" / "folder.bin", a), std::runtime_error);
  long pid = 0;
  EXPECT_TRUE(is_temp_file_name(".x.bin.tmp-1234", &pid));
  EXPECT_EQ(pid, 1234);
  EXPECT_FALSE(is_temp_file_name("x.bin", &pid));
  EXPECT_FALSE(is_temp_file_name(".x.bin.tmp-12a", &pid));
  fs::remove_all(dir);
}

TEST(SnapshotStore, KeepsTheNewestTwo) {
  const fs::path dir = fresh_folder("keep");
  SnapshotStore store(dir, "learner");
  EXPECT_FALSE(store.load_newest("learner", {}).has_value());
  for (int i = 1; i <= 5; ++i) {
    SnapshotBuilder b("learner");
    b.section("n").u32(static_cast<std::uint32_t>(i));
    const fs::path written = store.write(b.finish());
    EXPECT_EQ(written.filename().string(), "learner-00000000000" + std::to_string(i) + ".snap");
  }
  EXPECT_EQ(store.list().size(), 2u);
  EXPECT_EQ(store.newest_sequence(), 5u);
  std::uint32_t n = 0;
  const auto loaded = store.load_newest("learner", [&](const SnapshotFile& f) { n = f.section("n").u32("n"); });
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(n, 5u);
  EXPECT_TRUE(loaded->skipped.empty());
  // Another role in the same folder is another store.
  SnapshotStore other(dir, "learner-2");
  EXPECT_FALSE(other.load_newest("learner", {}).has_value());
  EXPECT_THROW(SnapshotStore(dir, "Bad Role"), std::invalid_argument);
  fs::remove_all(dir);
}

TEST(SnapshotStore, CorruptOrTruncatedNewestFallsBackAndIsReported) {
  for (const std::string damage : {"truncate", "flip", "empty", "accept-throws"}) {
    const fs::path dir = fresh_folder("fallback_" + damage);
    SnapshotStore store(dir, "replay");
    for (std::uint32_t i = 1; i <= 2; ++i) {
      SnapshotBuilder b("replay");
      b.section("table").u32(i);
      b.section("ingest").u64(i);
      store.write(b.finish());
    }
    const fs::path newest = store.list().front();
    std::vector<std::uint8_t> bytes = read_file(newest);
    if (damage == "truncate") bytes.resize(bytes.size() / 2);
    if (damage == "flip") bytes[bytes.size() - 30] ^= 0x10;  // in the last section's payload
    if (damage == "empty") bytes.clear();
    {
      std::ofstream out(newest, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    }
    std::uint32_t table = 0;
    const auto loaded = store.load_newest("replay", [&](const SnapshotFile& f) {
      Reader r = f.section("table");
      const std::uint32_t v = r.u32("value");
      if (damage == "accept-throws" && v == 2) r.fail("value", "refused by the caller");
      table = v;
    });
    ASSERT_TRUE(loaded.has_value()) << damage;
    EXPECT_EQ(table, 1u) << damage;
    EXPECT_EQ(loaded->sequence, 1u);
    ASSERT_EQ(loaded->skipped.size(), 1u) << damage;
    EXPECT_EQ(loaded->skipped[0].file, newest.string());
    EXPECT_FALSE(loaded->skipped[0].reason.empty());
    if (damage == "flip") {
      EXPECT_EQ(loaded->skipped[0].section, "ingest") << loaded->skipped[0].reason;
    }
    if (damage == "accept-throws") {
      EXPECT_EQ(loaded->skipped[0].section, "table");
    }
    // The next write keeps the good one (not counting the corrupt) and the new one.
    SnapshotBuilder b("replay");
    b.section("table").u32(3);
    store.write(b.finish());
    const std::vector<fs::path> left = store.list();
    if (damage != "accept-throws") {
      ASSERT_EQ(left.size(), 2u);
      EXPECT_EQ(left[0].filename(), "replay-000000000003.snap");
      EXPECT_EQ(left[1].filename(), "replay-000000000001.snap") << damage << ": the corrupt one went first";
    }
    fs::remove_all(dir);
  }
}

TEST(SnapshotStore, NothingVerifiesMeansNothingLoaded) {
  const fs::path dir = fresh_folder("none");
  SnapshotStore store(dir, "learner");
  SnapshotBuilder b("policy");  // another kind
  b.section("x");
  store.write(b.finish());
  std::vector<SnapshotStore::Skipped> skipped;
  EXPECT_FALSE(store.load_newest("learner", {}, &skipped).has_value());
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].reason.find("a 'policy' file where a 'learner' file is expected"), std::string::npos);
  fs::remove_all(dir);
}

// A process killed in the middle of a snapshot (the test hook aborts it): the torn temporary
// file is never read, it is removed, and the previous snapshot loads.
TEST(SnapshotStoreDeathTest, CrashMidWriteLeavesThePreviousSnapshot) {
  GTEST_FLAG_SET(death_test_style, "fast");
  const fs::path dir = fresh_folder("crash");
  SnapshotStore store(dir, "learner");
  SnapshotBuilder first("learner");
  first.section("weights").floats(std::vector<float>(1000, 1.0f));
  store.write(first.finish());
  SnapshotBuilder second("learner");
  second.section("weights").floats(std::vector<float>(1000, 2.0f));
  const std::vector<std::uint8_t> bytes = second.finish();
  EXPECT_DEATH(
      {
        ::setenv("DDSRL_TEST_CRASH_SNAPSHOT", std::to_string(bytes.size() / 2).c_str(), 1);
        store.write(bytes);
      },
      "DDSRL_TEST_CRASH_SNAPSHOT: abort after");
  int temps = 0;
  for (const auto& e : fs::directory_iterator(dir)) temps += is_temp_file_name(e.path().filename().string());
  EXPECT_EQ(temps, 1) << "the torn temporary file is there";
  EXPECT_EQ(store.list().size(), 1u);
  float w = 0;
  const auto loaded = store.load_newest("learner", [&](const SnapshotFile& f) { w = f.section("weights").floats("w", 1000)[0]; });
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->sequence, 1u);
  EXPECT_EQ(w, 1.0f);
  temps = 0;
  for (const auto& e : fs::directory_iterator(dir)) temps += is_temp_file_name(e.path().filename().string());
  EXPECT_EQ(temps, 0) << "stale temporary files are removed";
  // The hook counts over writes and can select files by name.
  EXPECT_DEATH(
      {
        ::setenv("DDSRL_TEST_CRASH_SNAPSHOT", (std::to_string(bytes.size() + bytes.size() / 2) + ":learner-").c_str(), 1);
        write_file_atomic(dir / "unrelated.bin", bytes);  // not counted: its name does not match
        store.write(bytes);                               // counted, completes
        store.write(bytes);                               // torn
      },
      "abort after");
  EXPECT_EQ(store.newest_sequence(), 2u);
  fs::remove_all(dir);
}
