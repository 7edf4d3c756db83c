// `ddsrl bench transport`: what the DDS layer and the replay service take in on this machine
// with a given QoS file. W writer processes publish the experience chunks an actor of a run
// config would (bench/transport_chunks: its env stepped with random actions, fleet.chunk_steps
// vector steps of its envs per actor) into one reader, one mode after another in the same run:
//   raw     the minimal Fast DDS pair (core/dds/raw_pair) in this process: the yardstick;
//   layer   ddsrl's Participant/Writer/Reader in this process, validating every chunk as the
//           replay does;
//   replay  a real `ddsrl replay CONFIG` process with the config's tables as configured (rate
//           limiter, n-step), and this process as its learner, asking for batches of the
//           config's size as fast as they come back (fleet.inflight in flight, no training):
//           what the replay takes in when sampling paces it;
//   intake  the same replay process with its rate limiter's ratio out of the way
//           (samples_per_insert 1e-6) and no learner: the replay's intake alone.
// Writers into a replay process pace themselves as the config's actors do (fleet.pacing_window
// chunks beyond the newest the replay reports taken in); into this process they do not.
// Then the config's model as Parameters to R reader processes (the actors' view) at a steady
// rate. It reports chunks/s, transitions/s, MB/s, loss and latency p50/p99: send to take on the
// clock the processes share (raw, layer), and for the replay process its own intake latency
// counters (the writers' source timestamps to its take, the last 1,024 chunks).
#pragma once

#include <string>
#include <vector>

namespace ddsrl::bench {

struct TransportArgs {
  std::string config;       // a run config (off-policy); empty: the cartpole_dqn preset
  int chunk_steps = 0;      // vector steps per chunk; 0: the config's fleet.chunk_steps
  std::string qos;          // empty: deploy/qos/default.xml
  std::string security;     // a keystore (ddsrl security init): DDS Security on, each participant
                            // as the role it stands for; the raw mode is then skipped
  std::vector<std::string> modes{"raw", "layer", "replay", "intake"};
  int writers = 4;
  int pacing_window = -1;   // into a replay process: chunks a writer keeps beyond what the replay
                            // took in, as actors do; -1: the config's fleet.pacing_window; 0: none
  double seconds = 3;       // each writer publishes this long
  int param_readers = 4;
  double param_hz = 100;
  int domain = -1;          // -1: from the process id
  bool json = false;
  // A child of the benchmark (hidden options): "writer" or "param-reader".
  std::string child, mode, run, out;
  int index = 0;
  int pace = 0;                // writers: the pacing window (0: none)
  std::uint64_t start_ns = 0;  // writers: when to begin (steady clock, ns)
};

// Runs the benchmark (or, with `child`, one of its child processes) and prints the results;
// returns the exit status. Throws core::dds::DdsError for a QoS file that does not load,
// core::ConfigError for a config that does not load or is on-policy, std::runtime_error when
// a child process fails (naming its log).
int run_bench_transport(TransportArgs args);

}  // namespace ddsrl::bench
