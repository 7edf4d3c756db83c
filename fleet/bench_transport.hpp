// `ddsrl bench transport`: what the DDS layer moves on this machine with a given QoS file.
// W writer processes publish synthetic CartPole-sized experience chunks into one reader (this
// process) three ways, one after another in the same run:
//   raw     the minimal Fast DDS pair (core/dds/raw_pair): the yardstick;
//   layer   ddsrl's Participant/Writer/Reader with the replay's validation of every chunk;
//   replay  the replay service's whole ingest: validation, n-step streams, table inserts;
// and then Parameters of a 64x64 CartPole actor-critic to R reader processes (the actors'
// view) at a steady rate. It reports samples/s, transitions/s, MB/s, loss, and latency
// p50/p99 (send to take, CLOCK_MONOTONIC shared by the processes), and layer/raw as a ratio.
#pragma once

#include <CLI/CLI.hpp>

namespace ddsrl::fleet {

// Adds `transport` under `bench`.
void add_bench_transport(CLI::App* bench, int& exit_code);

}  // namespace ddsrl::fleet
