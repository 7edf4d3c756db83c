// A real `ddsrl replay` (or other role's) process for tests that play its peers from the test process: started
// on a domain and run of the test's own, SIGKILLed and its Fast DDS files removed at the end,
// pass or fail. And the CartPole chunks such tests send it.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cartpole_chunk.hpp"
#include "core/dds/participant.hpp"
#include "launcher/child_process.hpp"
#include "launcher/shm_cleanup.hpp"

namespace ddsrl::testing_fleet {

// A real `ddsrl ROLE CONFIG` process (extra arguments after the run and domain).
class RoleProcess {
 public:
  // `config`: a file of deploy/configs. `log`: where its output goes.
  RoleProcess(const std::string& role, const std::string& config, const std::string& run, int domain,
              const std::string& log, const std::vector<std::string>& extra = {})
      : domain_(domain), child_(arguments(role, config, run, domain, extra), log) {}
  ~RoleProcess() {
    child_.signal(SIGKILL);
    while (!child_.poll()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    launcher::remove_abandoned_fastdds_files(locked_, domain_);
  }
  RoleProcess(const RoleProcess&) = delete;
  RoleProcess& operator=(const RoleProcess&) = delete;

  // Once it is up (a writer of ours matched it): notes its Fast DDS files, removed at the end.
  void note_files() { locked_ = launcher::shm_files_locked_by({child_.pid()}); }
  launcher::ChildProcess& child() { return child_; }

 private:
  static std::vector<std::string> arguments(const std::string& role, const std::string& config, const std::string& run,
                                            int domain, const std::vector<std::string>& extra) {
    std::vector<std::string> a{DDSRL_BINARY, role, DDSRL_SOURCE_DIR "/deploy/configs/" + config, "--run", run, "--domain",
                               std::to_string(domain)};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  int domain_;
  std::set<std::string> locked_;
  launcher::ChildProcess child_;
};

class ReplayProcess : public RoleProcess {
 public:
  ReplayProcess(const std::string& config, const std::string& run, int domain, const std::string& log)
      : RoleProcess("replay", config, run, domain, log) {}
};


}  // namespace ddsrl::testing_fleet
