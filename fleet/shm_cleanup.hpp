// Fast DDS's shared-memory transport leaves its files in /dev/shm when a process is killed
// hard (SIGKILL, a crash). The launcher removes what its own run left: files that appeared
// while it ran and that no living process holds. Whether a segment is held is Fast DDS's own
// test (as `fastdds shm clean` does): its lock file "<name>_el" is flock()ed by the owner
// while it lives, so a lock we can take means the owner is gone.
#pragma once

#include <set>
#include <string>

namespace ddsrl::fleet {

// The names in /dev/shm now.
std::set<std::string> shm_entries();

// Removes the Fast DDS files that are not in `before` and whose owners are gone (plus their
// lock and semaphore files). Returns how many files were removed. Never touches files of
// running processes, so concurrent runs are safe.
int remove_abandoned_fastdds_files(const std::set<std::string>& before);

}  // namespace ddsrl::fleet
