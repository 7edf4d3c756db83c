// core/paths: paths from a Control command stay inside the run folder, lexically
// (confined_path) and through the file system's links (make_confined_folders).
#include "core/paths.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/quoted.hpp"

namespace fs = std::filesystem;
using ddsrl::core::confined_path;
using ddsrl::core::make_confined_folders;
using ddsrl::core::quoted;

namespace {

struct Folder {
  Folder() : dir(fs::temp_directory_path() / ("ddsrl-paths-test-" + std::to_string(getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir / "run");
    fs::create_directories(dir / "outside");
  }
  ~Folder() { fs::remove_all(dir); }
  fs::path dir;
};

}  // namespace

TEST(Paths, ConfinedPathRefusesWhatLeavesTheFolderAndQuotesItsStart) {
  std::string why;
  EXPECT_EQ(confined_path("/r", "a/b", why), fs::path("/r/a/b"));
  for (const char* bad : {"", "/etc/x", "../x", "a/../../x", "./x", "ck\x01"}) {
    EXPECT_TRUE(confined_path("/r", bad, why).empty()) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
  EXPECT_TRUE(confined_path("/r", std::string(120000, '/'), why).empty());
  EXPECT_LT(why.size(), 200u) << "a hostile path is quoted by its start";
}

TEST(Paths, ALinkUnderTheFolderDoesNotCarryAWriteOutsideIt) {
  Folder f;
  const fs::path base = f.dir / "run" / "checkpoints";
  std::string why;
  const fs::path fine = confined_path(base, "a/b/ck", why);
  EXPECT_EQ(make_confined_folders(base, fine), "");
  EXPECT_TRUE(fs::is_directory(base / "a" / "b"));
  fs::create_directory_symlink(f.dir / "outside", base / "lnk");
  const fs::path escaping = confined_path(base, "lnk/evil", why);
  ASSERT_FALSE(escaping.empty()) << "lexically fine";
  const std::string refused = make_confined_folders(base, escaping);
  EXPECT_NE(refused.find("outside " + fs::canonical(base).string()), std::string::npos) << refused;
  fs::create_symlink(f.dir / "outside" / "target", base / "a" / "file");
  EXPECT_NE(make_confined_folders(base, base / "a" / "file").find("a symbolic link"), std::string::npos);
  EXPECT_NE(make_confined_folders(base, base / "lnk" / "x" / "y" / "ck").find("outside"), std::string::npos);
  EXPECT_TRUE(fs::is_empty(f.dir / "outside")) << "nothing was made outside, not even a folder";
}

TEST(Quoted, ControlCharactersAndLengthAreTamed) {
  EXPECT_EQ(quoted("plain"), "plain");
  EXPECT_EQ(quoted("a\x1b[2Jb\n"), "a?[2Jb?");
  EXPECT_EQ(quoted(std::string(100, 'x'), 10), "xxxxxxxxxx... (100 bytes)");
  // UTF-8: kept when valid, never cut inside a character; invalid bytes shown as '?'.
  EXPECT_EQ(quoted("r\xc3\xa9sum\xc3\xa9"), "r\xc3\xa9sum\xc3\xa9");
  EXPECT_EQ(quoted("ab\xc3\xa9", 3), "ab... (4 bytes)");
  EXPECT_EQ(quoted("ab\xff" "cd\xc3"), "ab?cd?");
  EXPECT_EQ(quoted("\xc0\xaf\xe2\x82"), "????") << "overlong and cut sequences";
}
