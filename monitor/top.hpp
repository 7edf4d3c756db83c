// `ddsrl top [--domain D] [--run RUN] [--qos FILE] [--once [--json]]`: every run on a DDS
// domain, live, from the Status topic alone (read-only: it writes nothing, so it can watch
// runs started by hand and never disturbs one), refreshed twice a second like htop. Keys:
// up/down or j/k select a run, s cycles the sort column, r reverses it, q (or Ctrl-C) quits.
// --once listens for --seconds (2) and prints one snapshot, as text or with --json as one JSON
// object (monitor/fleet_view.hpp's to_json), for scripts. With --security, a handshake of its
// participant open for 5 s (Fast DDS 2.9's stall) makes it join again with a new one (each
// rejoin doubling the wait before the next, up to 80 s).
#pragma once

#include <string>

namespace ddsrl::monitor {

struct TopOptions {
  int domain = 0;
  std::string run;  // empty: every run (the partition "*")
  std::string qos;  // empty: qos/default.xml of the data folder
  std::string security;  // a keystore: its "monitor" identity, which may read Status only
  bool once = false, json = false;
  double seconds = 2.0;  // --once: how long to listen
};

// Returns the exit status: 0 (quit with q, or --once listened its seconds), 130 when SIGINT or
// SIGTERM ended it (a --once listen still prints what it heard until then). Throws std::runtime_error (no terminal without --once) or
// core::dds::DdsError.
int top(const TopOptions& options);

}  // namespace ddsrl::monitor
