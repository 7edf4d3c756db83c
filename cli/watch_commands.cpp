#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "core/dds/participant.hpp"
#include "monitor/top.hpp"
#include "report/report.hpp"

namespace ddsrl::cli {

void add_watch_commands(CLI::App& app, int& exit_code) {
  auto t = std::make_shared<monitor::TopOptions>();
  CLI::App* top = app.add_subcommand("top", "live view of every run on a DDS domain, from their Status heartbeats");
  top->add_option("--domain", t->domain, "DDS domain id")->default_val(0)->check(CLI::Range(0, core::dds::kMaxDomain));
  top->add_option("--run", t->run, "only this run (its DDS partition)")->check(run_name(/*empty_means_all=*/true));
  top->add_option("--qos", t->qos, "Fast DDS profile file (default: qos/default.xml of the data folder)")
      ->check(CLI::ExistingFile);
  top->add_option("--security", t->security, "DDS Security keystore (ddsrl security init): its monitor identity")
      ->check(CLI::ExistingDirectory);
  top->add_flag("--once", t->once, "print one snapshot and exit");
  top->add_flag("--json", t->json, "with --once: the snapshot as one JSON object");
  top->add_option("--seconds", t->seconds, "with --once: seconds to listen first")
      ->capture_default_str()
      ->check(finite_number() & CLI::Range(0.1, 3600.0));
  top->callback([t, &exit_code] {
    if (t->json && !t->once) throw CLI::ValidationError("--json", "needs --once");
    exit_code = monitor::top(*t);
  });

  auto r = std::make_shared<report::ReportOptions>();
  CLI::App* rep = app.add_subcommand("report", "curves of run folders in one self-contained HTML page (and PNGs)");
  rep->add_option("runs", r->runs, "run folders (of ddsrl launch or ddsrl train)")->required()->check(CLI::ExistingDirectory);
  rep->add_option("-o,--out", r->out, "the HTML file")->capture_default_str();
  rep->add_option("--png", r->png_dir, "also write each figure as DIR/<figure>.png");
  rep->add_option("--width", r->width, "figure width in pixels")->capture_default_str()->check(CLI::Range(320, 4000));
  rep->add_option("--height", r->height, "figure height in pixels")->capture_default_str()->check(CLI::Range(200, 3000));
  rep->add_option("--title", r->title, "the page's title")->capture_default_str();
  auto json = std::make_shared<bool>(false);
  rep->add_flag("--json", *json, "print what was written as one JSON object");
  rep->callback([r, json, &exit_code] {
    const nlohmann::json done = report::write_report(*r);
    if (*json) {
      std::cout << done.dump() << std::endl;
    } else {
      std::cout << "report of " << r->runs.size() << " run" << (r->runs.size() == 1 ? "" : "s") << ": "
                << done["figures"].size() << " figures in " << r->out;
      if (!r->png_dir.empty()) std::cout << ", PNGs in " << r->png_dir;
      std::cout << '\n';
    }
    exit_code = 0;
  });
}

}  // namespace ddsrl::cli
