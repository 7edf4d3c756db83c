#include <memory>

#include "bench/bench_nn.hpp"
#include "bench/bench_snapshot.hpp"
#include "bench/bench_transport.hpp"
#include "bench/bench_wire.hpp"
#include "cli/commands.hpp"
#include "core/dds/participant.hpp"

namespace ddsrl::cli {

void add_bench_commands(CLI::App& app, int& exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "benchmarks (medians of repeated runs)");
  bench->require_subcommand(1);

  auto nn_args = std::make_shared<bench::NnBenchArgs>();
  CLI::App* nn = bench->add_subcommand("nn", "network and learner update throughput on one thread");
  nn->add_option("--seconds", nn_args->seconds, "seconds per run")->capture_default_str()->check(finite_number() & CLI::Range(0.01, 600.0));
  nn->add_option("--repeats", nn_args->repeats, "runs; the median is reported")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  nn->add_flag("--json", nn_args->json, "print one JSON object");
  nn->callback([nn_args, &exit_code] { exit_code = bench::run_bench_nn(*nn_args); });

  auto snap = std::make_shared<bench::SnapshotBenchArgs>();
  CLI::App* s = bench->add_subcommand("snapshot", "cost of durable snapshots: a replay table and a learner");
  s->add_option("--env", snap->env, "environment the transitions come from (discrete actions)")->capture_default_str();
  s->add_option("--items", snap->items, "transitions in the table")->capture_default_str()->check(CLI::Range(1L, 100000000L));
  s->add_option("--repeats", snap->repeats, "runs; the median is reported")->capture_default_str()->check(CLI::Range(1, 100));
  s->add_option("--dir", snap->dir, "folder for the files (default: a temporary one, removed after)");
  s->add_flag("--json", snap->json, "print one JSON object");
  s->callback([snap, &exit_code] { exit_code = bench::run_bench_snapshot(*snap); });

  auto a = std::make_shared<bench::TransportArgs>();
  CLI::App* t = bench->add_subcommand("transport", "experience and parameter throughput, loss and latency over DDS");
  t->add_option("--qos", a->qos, "Fast DDS profile file (default: deploy/qos/default.xml)");
  t->add_option("--security", a->security, "DDS Security keystore (ddsrl security init); skips the raw mode")
      ->check(CLI::ExistingDirectory);
  t->add_option("--writers", a->writers, "writer processes")->capture_default_str()->check(CLI::Range(1, 64));
  t->add_option("--pacing-window", a->pacing_window,
                "into a replay process, chunks each writer keeps beyond what it took in, as actors do (default: the config's fleet.pacing_window; 0: no pacing)")
      ->check(CLI::Range(0, 1 << 16));
  t->add_option("--config", a->config, "off-policy run config or preset whose actors' chunks and replay tables to use (default: cartpole_dqn)")
      ->transform(config_file());
  t->add_option("--chunk-steps", a->chunk_steps, "vector steps per chunk (default: the config's fleet.chunk_steps)")
      ->check(CLI::Range(1, 1 << 16));
  t->add_option("--modes", a->modes, "what to measure, in order: raw, layer, replay, intake")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::IsMember({"raw", "layer", "replay", "intake"}));
  t->add_option("--seconds", a->seconds, "seconds each writer publishes")
      ->capture_default_str()
      ->check(finite_number() & CLI::Range(0.1, 600.0));
  t->add_option("--param-readers", a->param_readers, "parameter reader processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  t->add_option("--param-hz", a->param_hz, "parameter publications per second")
      ->capture_default_str()
      ->check(finite_number() & CLI::Range(1.0, 10000.0));
  t->add_option("--domain", a->domain, "DDS domain id (default: from the process id)")->check(CLI::Range(0, core::dds::kMaxDomain));
  t->add_flag("--json", a->json, "print one JSON object");
  // The benchmark's own children.
  t->add_option("--child", a->child)->group("");
  t->add_option("--mode", a->mode)->group("");
  t->add_option("--index", a->index)->group("");
  t->add_option("--run", a->run)->group("");
  t->add_option("--out", a->out)->group("");
  t->add_option("--start-ns", a->start_ns)->group("");
  t->add_option("--pace", a->pace)->group("");
  t->callback([a, &exit_code] { exit_code = bench::run_bench_transport(*a); });

  auto w = std::make_shared<bench::WireBenchArgs>();
  CLI::App* wire = bench->add_subcommand("wire", "bytes on the wire per env step and per update, from a config's messages");
  wire->add_option("configs", w->configs, "config files or presets (default: the fleet presets)")->transform(config_file());
  wire->add_option("--link-gbps", w->link_gbps, "link speed for the env steps/s it carries")
      ->capture_default_str()
      ->check(finite_number() & CLI::Range(0.001, 10000.0));
  wire->add_flag("--json", w->json, "print one JSON object");
  wire->callback([w, &exit_code] { exit_code = bench::run_bench_wire(*w); });
}

}  // namespace ddsrl::cli
