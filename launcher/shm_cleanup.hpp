// Fast DDS's shared-memory transport keeps files in /dev/shm: a segment per participant
// ("fastrtps_<16 hex>" with its lock "..._el") and one per port ("fastrtps_port<N>" with
// "sem.fastrtps_port<N>_mutex" and, while a listener owns it, "..._el"). A process killed hard
// leaves its segment; even a clean exit can leave port files no listener owns any more. The
// launcher removes what its own run left, and nothing else:
//   - segments it saw locked by its own processes (recorded while they ran, from /proc/locks)
//     whose lock is free now (Fast DDS's own test, as `fastdds shm clean` does);
//   - port files of its own DDS domain (ports 7400 + 250 d ... + 249) that no listener holds
//     and no process has open or mapped. A port outlives its listener (a `top` that ended) in
//     the senders that wrote to it: they keep its mapping and never open it again, so a port
//     file unlinked under them is one a later listener with the same participant id makes
//     anew, and they write into the old one for good (a live fleet unheard by every later
//     `top` and `control` on the low participant ids). "Nobody has it open" is the kernel's
//     word: a write lease (fcntl F_SETLEASE), granted only then and held while the file is
//     unlinked; a file whose lease cannot be taken (another user's, for a process without
//     CAP_LEASE: root may take it, and does when nobody uses it) is left alone. A listener
//     that opens the file in the one system call between the last check and the unlink still
//     gets the unlinked file: narrowed, not closed.
//   - segments whose lock is free that were made while the run lived and that no registry
//     entry names: a process started in the last second before its launcher was SIGKILLed was
//     never seen (the launcher looks once a second), and died with it.
// Files of concurrent runs are in use (locked) or on other domains, so they are never touched.
// The third rule may take a dead segment of another Fast DDS program that died meanwhile: its
// owner is gone too (what `fastdds shm clean` removes). A dead owner's segment is unlinked even
// if a reader still maps it: that mapping stays valid, and no new participant shares the name.
// Only regular files are removed, and lock files are opened without blocking or following links.
#pragma once

#include <sys/types.h>

#include <set>
#include <string>

namespace ddsrl::launcher {

// The /dev/shm names flock()ed right now by one of `pids`. Never throws.
std::set<std::string> shm_files_locked_by(const std::set<pid_t>& pids);

// Removes /dev/shm/`name` if no process has it open or mapped (the write lease above), or says
// why not: in use (or its lease could not be taken: another user's), or gone already. Never
// throws; signals nothing to this process (a lease broken meanwhile is sent as SIGURG, ignored).
enum class Removal { kRemoved, kInUse, kGone };
Removal remove_if_unused(const std::string& name);

// Removes the abandoned files of the first two rules; returns how many were removed.
int remove_abandoned_fastdds_files(const std::set<std::string>& seen_locked, int domain);

// The third rule: removes the participant segments (not ports) whose lock is free, whose lock
// file was made at `since` (seconds since the epoch) or later, and whose lock is not in
// `named`. A live participant takes its lock right after making the file, so one made in the
// last half second is looked at again when that old (this may wait up to 0.5 s). Returns how
// many files were removed.
int remove_unnamed_dead_segments(double since, const std::set<std::string>& named);

}  // namespace ddsrl::launcher
