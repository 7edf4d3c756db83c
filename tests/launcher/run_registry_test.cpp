// The run registry's cleanup takes its orders from files in a shared tmpfs: it removes only
// plain Fast DDS names in /dev/shm and benchmark folders whose own owner is gone.
#include "launcher/run_registry.hpp"

#include "launcher/shm_cleanup.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;
using ddsrl::launcher::is_scratch_folder;
using ddsrl::launcher::mark_scratch_folder;
using ddsrl::launcher::RunRegistry;

namespace {

// A registry folder of the test's own, an entry in it as a dead launcher would have left it.
struct Registry {
  Registry() : dir(fs::temp_directory_path() / ("ddsrl-registry-test-" + std::to_string(getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Registry() { fs::remove_all(dir); }
  void dead_entry(const std::string& run, const std::string& files, const std::string& scratch) const {
    // A start time of -1 names no process: the launcher is gone, and the segments made in its
    // time are not looked for (that would sweep what concurrent tests' killed processes left).
    std::ofstream(dir / (run + ".json")) << R"({"run":")" << run << R"(","domain":7,"launcher_pid":1,)"
                                         << R"("launcher_start":-1,"files":)" << files << R"(,"scratch":")" << scratch
                                         << R"("})";
  }
  fs::path dir;
};

std::string make_scratch() {
  char tmpl[] = "/tmp/ddsrl-bench-XXXXXX";
  EXPECT_NE(mkdtemp(tmpl), nullptr);
  return tmpl;
}

}  // namespace

TEST(RunRegistry, FileNamesThatLeaveDevShmAreIgnored) {
  Registry r;
  const fs::path victim = fs::temp_directory_path() / ("ddsrl-victim-" + std::to_string(getpid()));
  fs::create_directories(victim);
  std::ofstream(victim / "seg_el") << "x";
  std::ofstream(victim / "seg") << "x";
  const std::string up = "fastrtps_x/../../.." + victim.string() + "/seg_el";
  r.dead_entry("probe-escape", "[\"" + up + "\"]", "");
  const RunRegistry::Cleaned c = RunRegistry(r.dir.string()).clean_dead_runs();
  EXPECT_EQ(c.runs, std::vector<std::string>{"probe-escape"}) << "the dead entry is dropped";
  EXPECT_TRUE(fs::exists(victim / "seg_el")) << "a name with a '/' is not a Fast DDS file of /dev/shm";
  EXPECT_TRUE(fs::exists(victim / "seg"));
  fs::remove_all(victim);
}

TEST(RunRegistry, OnlyABenchFolderWhoseOwnerIsGoneIsRemoved) {
  Registry r;
  const std::string live = make_scratch();
  mark_scratch_folder(live);  // this process: alive
  EXPECT_FALSE(is_scratch_folder(live));
  r.dead_entry("probe-live", "[]", live);
  EXPECT_EQ(RunRegistry(r.dir.string()).clean_dead_runs().scratch_folders, 0);
  EXPECT_TRUE(fs::exists(live)) << "an entry's word does not get a live benchmark's folder removed";
  // Its owner gone (pid 1, another start time): removed.
  std::ofstream(live + "/.owner") << "1 12345\n";
  EXPECT_TRUE(is_scratch_folder(live));
  r.dead_entry("probe-dead", "[]", live);
  EXPECT_EQ(RunRegistry(r.dir.string()).clean_dead_runs().scratch_folders, 1);
  EXPECT_FALSE(fs::exists(live));
  // Unmarked, not of the pattern, or a link: never.
  const std::string unmarked = make_scratch();
  EXPECT_FALSE(is_scratch_folder(unmarked));
  fs::remove_all(unmarked);
  EXPECT_FALSE(is_scratch_folder("/tmp/ddsrl-bench-../etc"));
  EXPECT_FALSE(is_scratch_folder("/tmp/probe"));
  const std::string target = make_scratch();
  std::ofstream(target + "/.owner") << "1 12345\n";
  const std::string link = "/tmp/ddsrl-bench-L" + std::to_string(getpid() % 100000);
  if (link.size() == std::string("/tmp/ddsrl-bench-XXXXXX").size()) {
    fs::remove(link);
    fs::create_directory_symlink(target, link);
    EXPECT_FALSE(is_scratch_folder(link)) << "a link is not followed";
    fs::remove(link);
  }
  fs::remove_all(target);
}

// A cleaner claims a dead run by renaming its entry: a run another live cleaner claimed is
// left to it, one a dead cleaner claimed is finished, and cleaners racing clean, count and name
// each run once.
TEST(RunRegistry, EachDeadRunIsCleanedByOneCleaner) {
  Registry r;
  r.dead_entry("claimed-live", "[]", "");
  fs::rename(r.dir / "claimed-live.json", r.dir / ("claimed-live.json.cleaning-" + std::to_string(getpid())));
  // A pid nobody has: a child that exited.
  const pid_t gone = fork();
  if (gone == 0) _exit(0);
  waitpid(gone, nullptr, 0);
  r.dead_entry("claimed-dead", "[]", "");
  fs::rename(r.dir / "claimed-dead.json", r.dir / ("claimed-dead.json.cleaning-" + std::to_string(gone)));
  RunRegistry::Cleaned c = RunRegistry(r.dir.string()).clean_dead_runs();
  EXPECT_EQ(c.runs, std::vector<std::string>{"claimed-dead"}) << "the dead cleaner's run is finished, the live one's left";
  EXPECT_TRUE(fs::exists(r.dir / ("claimed-live.json.cleaning-" + std::to_string(getpid()))));
  EXPECT_FALSE(fs::exists(r.dir / ("claimed-dead.json.cleaning-" + std::to_string(gone))));
  fs::remove(r.dir / ("claimed-live.json.cleaning-" + std::to_string(getpid())));

  // Racing: 4 cleaners in threads over 200 dead runs, each with a scratch folder to remove.
  std::vector<std::string> folders;
  for (int i = 0; i < 200; ++i) {
    folders.push_back(make_scratch());
    std::ofstream(folders.back() + "/.owner") << "1 12345\n";
    r.dead_entry("race-" + std::to_string(i), "[]", folders.back());
  }
  std::vector<RunRegistry::Cleaned> results(4);
  std::vector<std::thread> cleaners;
  for (auto& result : results) {
    cleaners.emplace_back([&r, &result] { result = RunRegistry(r.dir.string()).clean_dead_runs(); });
  }
  for (auto& t : cleaners) t.join();
  std::vector<std::string> named;
  int removed = 0;
  for (const auto& result : results) {
    named.insert(named.end(), result.runs.begin(), result.runs.end());
    removed += result.scratch_folders;
  }
  std::sort(named.begin(), named.end());
  EXPECT_EQ(named.size(), 200u) << "each run named once";
  EXPECT_EQ(std::adjacent_find(named.begin(), named.end()), named.end()) << "no run named twice";
  EXPECT_EQ(removed, 200) << "each folder counted once, by the cleaner that removed it";
  for (const auto& f : folders) EXPECT_FALSE(fs::exists(f)) << f;
  EXPECT_TRUE(fs::is_empty(r.dir)) << "no entry or claim is left";
}

TEST(RunRegistry, UnreadableEntriesAreDroppedAndReported) {
  Registry r;
  std::ofstream(r.dir / "torn.json") << R"({"run":"torn","domain":7,"launcher_pi)";
  std::ofstream(r.dir / "typed.json") << R"({"run":"typed","domain":"seven","launcher_pid":1,"launcher_start":12345,"files":[]})";
  // Readable files but a bad name: found unreadable before anything was removed.
  const std::string shm = "fastrtps_ddsrl_registry_test_" + std::to_string(getpid());
  std::ofstream("/dev/shm/" + shm) << "x";
  std::ofstream("/dev/shm/" + shm + "_el") << "x";  // its lock, free: the segment of a dead process
  std::ofstream(r.dir / "named.json") << R"({"run":5,"domain":7,"launcher_pid":1,"launcher_start":12345,"files":[")"
                                      << shm << R"(_el"]})";
  r.dead_entry("fine", "[]", "");
  // A FIFO would block a read for good; a domain out of range would overflow the port range.
  ASSERT_EQ(mkfifo((r.dir / "fifo.json").c_str(), 0600), 0);
  std::ofstream(r.dir / "far.json") << R"({"run":"far","domain":1e9,"launcher_pid":1,"launcher_start":12345,"files":[]})";
  const RunRegistry::Cleaned c = RunRegistry(r.dir.string()).clean_dead_runs();
  EXPECT_EQ(c.runs, std::vector<std::string>{"fine"});
  ASSERT_EQ(c.unreadable.size(), 5u);
  std::vector<std::string> names;
  for (const std::string& u : c.unreadable) names.push_back(u.substr(0, u.find(':')));
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"far.json", "fifo.json", "named.json", "torn.json", "typed.json"}))
      << "each named, with why";
  EXPECT_EQ(c.files, 0);
  EXPECT_TRUE(fs::exists("/dev/shm/" + shm) && fs::exists("/dev/shm/" + shm + "_el")) << "an unreadable entry removed nothing";
  fs::remove("/dev/shm/" + shm);
  fs::remove("/dev/shm/" + shm + "_el");
  EXPECT_TRUE(fs::is_empty(r.dir)) << "and dropped";
}

namespace {
// A file in /dev/shm made by the test, removed at its end.
struct ShmFile {
  explicit ShmFile(std::string n) : name(std::move(n)), path("/dev/shm/" + name) { std::ofstream(path) << std::string(4096, 'x'); }
  ~ShmFile() { fs::remove(path); }
  void made_at(time_t t) const {
    const timespec times[2] = {{t, 0}, {t, 0}};
    EXPECT_EQ(utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
  }
  std::string name, path;
};
}  // namespace

TEST(ShmCleanup, APortALiveProcessHasMappedIsNotRemoved) {
  // Domain 19 (ports 12150-12399), which no test runs on (tests/CMakeLists.txt): a port its
  // listener left (a `top` that ended) while a live sender (this test) still maps it.
  const ShmFile port("fastrtps_port12399");
  const int fd = ::open(port.path.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* map = mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  ::close(fd);
  const ShmFile port_el("fastrtps_port12399_el"), young_el_of_port("fastrtps_port12399_sl");
  port_el.made_at(time(nullptr) - 10);  // its dead listener's (SIGKILLed: Fast DDS left it)
  ddsrl::launcher::remove_abandoned_fastdds_files({}, 19);
  EXPECT_TRUE(fs::exists(port.path)) << "unlinked, a later listener of that id would make it anew, unheard by the sender";
  EXPECT_FALSE(fs::exists(port_el.path)) << "the dead listener's lock goes";
  EXPECT_TRUE(fs::exists(young_el_of_port.path)) << "a lock made just now: its listener may be about to take it";
  munmap(map, 4096);
  EXPECT_GE(ddsrl::launcher::remove_abandoned_fastdds_files({}, 19), 1);
  EXPECT_FALSE(fs::exists(port.path)) << "nobody maps it or listens on it: abandoned";
  // The same for a run's own listener's port, named by its lock: a sender that maps it keeps it.
  const ShmFile own("fastrtps_port12398"), own_el("fastrtps_port12398_el");
  const int open_fd = ::open(own.path.c_str(), O_RDONLY);  // open is enough: a sender's mapping holds it open
  ASSERT_GE(open_fd, 0);
  ddsrl::launcher::remove_abandoned_fastdds_files({own_el.name}, 18);
  EXPECT_TRUE(fs::exists(own.path));
  EXPECT_FALSE(fs::exists(own_el.path)) << "the dead listener's lock goes all the same (a new listener makes its own)";
  ::close(open_fd);
  ddsrl::launcher::remove_abandoned_fastdds_files({}, 19);
  EXPECT_FALSE(fs::exists(own.path)) << "unused now: a port of the domain without a listener";
  // A port gone already: its lock goes all the same.
  const ShmFile lone_el("fastrtps_port12397_el");
  EXPECT_EQ(ddsrl::launcher::remove_abandoned_fastdds_files({lone_el.name}, 18), 1);
  EXPECT_FALSE(fs::exists(lone_el.path));
}

TEST(ShmCleanup, SegmentsADeadRunNeverSawAreRemovedIfDeadAndMadeInItsTime) {
  // Made in 2001 (a time no real run of this machine covers, so that a concurrent cleanup
  // leaves them alone): a dead run that started in 2000 made them.
  const std::string stem = "fastrtps_ddsrltest" + std::to_string(getpid());
  const time_t y2000 = 946684800, y2001 = y2000 + 366 * 86400;
  const ShmFile dead(stem + "a"), dead_el(stem + "a_el");
  const ShmFile named(stem + "b"), named_el(stem + "b_el");
  const ShmFile held(stem + "c"), held_el(stem + "c_el");
  const ShmFile before(stem + "d"), before_el(stem + "d_el");
  const ShmFile young(stem + "e"), young_el(stem + "e_el");
  for (const ShmFile* f : {&dead_el, &named_el, &held_el, &young_el}) f->made_at(y2001);
  before_el.made_at(y2000 - 10);
  const timespec just_now[2] = {{0, UTIME_NOW}, {0, UTIME_NOW}};
  ASSERT_EQ(utimensat(AT_FDCWD, young_el.path.c_str(), just_now, 0), 0);
  const int lock = ::open(held_el.path.c_str(), O_RDONLY);
  ASSERT_EQ(flock(lock, LOCK_EX), 0);  // a live participant's
  const auto start = std::chrono::steady_clock::now();
  const int removed = ddsrl::launcher::remove_unnamed_dead_segments(static_cast<double>(y2000), {named_el.name});
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(300)) << "the young one settled first";
  ::close(lock);
  EXPECT_EQ(removed, 4) << "the dead one's and the young one's segment and lock";
  EXPECT_FALSE(fs::exists(dead.path) || fs::exists(dead_el.path));
  EXPECT_TRUE(fs::exists(named.path)) << "an entry names it: that run's own cleanup takes it";
  EXPECT_TRUE(fs::exists(held.path)) << "its owner lives";
  EXPECT_TRUE(fs::exists(before.path)) << "older than the run";
  EXPECT_FALSE(fs::exists(young.path)) << "made just now, looked at again half a second later: free still";
}

TEST(ShmCleanup, AFifoOrLinkPlantedAsALockNeverBlocksOrMisleadsTheCleanup) {
  // /dev/shm is world-writable: a FIFO named as a port's lock would block an open for reading
  // until a writer came, so every launch and `ddsrl clean` would hang there.
  const ShmFile port("fastrtps_port12396");
  const std::string fifo = "/dev/shm/fastrtps_port12396_el";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const ShmFile target("ddsrl-test-target-" + std::to_string(getpid()));
  const std::string link = "/dev/shm/fastrtps_port12395_el";
  fs::create_symlink(target.path, link);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ddsrl::launcher::remove_abandoned_fastdds_files({"fastrtps_port12396_el", "fastrtps_port12395_el"}, 19);
    _exit(0);
  }
  int status = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (waitpid(child, &status, WNOHANG) == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (waitpid(child, &status, WNOHANG) == 0) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    ADD_FAILURE() << "the cleanup blocked on a FIFO";
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(fs::exists(port.path)) << "a port whose lock is not a plain free file is not taken as abandoned";
  EXPECT_TRUE(fs::exists(fs::symlink_status(fifo)) && fs::exists(target.path));
  fs::remove(fifo);
  fs::remove(link);
}
