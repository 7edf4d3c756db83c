#include "report/report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <stdexcept>

#include "core/io/atomic_file.hpp"
#include "report/raster.hpp"

namespace ddsrl::report {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxPoints = 2000;  // per line; more rows are decimated (figure.hpp)

// What a figure plots of each run: (x, y) from metrics.csv, evaluations.csv or one learner metric.
struct Curve {
  std::string id, title, x_label, y_label;
  std::string file;  // "metrics" | "evaluations" | "learner"
  std::string x, y;  // columns, or for "learner" the metric's name in y and "env_steps" in x
  bool markers = false;
};

bool curve_of(const RunData& r, const Curve& c, std::vector<double>& x, std::vector<double>& y) {
  if (c.file == "metrics") {
    x = r.column(c.x);
    y = r.column(c.y);
  } else if (c.file == "evaluations") {
    if (!r.evaluations || !r.evaluations->has(c.x) || !r.evaluations->has(c.y)) return false;
    x = r.evaluations->numbers(c.x);
    y = r.evaluations->numbers(c.y);
  } else {
    auto m = r.learner.find(c.y);
    if (m == r.learner.end()) return false;
    x = c.x == "seconds" ? m->second.seconds : m->second.env_steps;
    y = m->second.value;
  }
  return true;
}

std::string run_label(const RunData& r) {
  std::string label = r.name;
  if (!r.seed.empty()) label += " (seed " + r.seed + ")";
  return label;
}

// Groups by config (but the seed), in the order their first run was given.
std::vector<std::vector<std::size_t>> groups_of(const std::vector<RunData>& runs) {
  std::vector<std::vector<std::size_t>> groups;
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    auto [it, fresh] = index.emplace(runs[i].group_key, groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  return groups;
}

Figure build(const std::vector<RunData>& runs, const std::vector<std::vector<std::size_t>>& groups, const Curve& c) {
  Figure f;
  f.id = c.id;
  f.title = c.title;
  f.x_label = c.x_label;
  f.y_label = c.y_label;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const Rgb color = palette(static_cast<int>(g));
    const bool several = groups[g].size() > 1;
    std::vector<Series> members;
    for (std::size_t i : groups[g]) {
      Series s;
      s.color = color;
      s.run = runs[i].dir;
      s.markers = c.markers;
      if (!curve_of(runs[i], c, s.x, s.y)) continue;
      s.rows = s.x.size();
      decimate(s.x, s.y, kMaxPoints);
      if (several) {
        s.faint = true;
        s.width = 1;
      } else {
        s.label = run_label(runs[i]);
      }
      members.push_back(std::move(s));
    }
    for (Series& s : members) f.series.push_back(s);
    if (!several) continue;
    std::vector<const Series*> ptrs;
    for (const Series& s : members) ptrs.push_back(&s);
    const Spread sp = spread(ptrs);
    if (sp.x.empty()) continue;
    const RunData& first = runs[groups[g].front()];
    f.bands.push_back({color, sp.x, sp.lo, sp.hi});
    Series median;
    median.kind = "median";
    median.color = color;
    median.width = 2.5;
    median.label = first.env + " " + first.algorithm + (first.command.empty() ? "" : " (" + first.command + ")") +
                   ": median of " + std::to_string(groups[g].size()) + " runs";
    median.x = sp.x;
    median.y = sp.median;
    median.rows = sp.x.size();
    f.series.push_back(std::move(median));
  }
  return f;
}

std::string id_of(const std::string& metric) {
  std::string id;
  for (char ch : metric) id += std::isalnum(static_cast<unsigned char>(ch)) ? static_cast<char>(std::tolower(ch)) : '_';
  return id;
}

}  // namespace

std::vector<Figure> build_figures(const std::vector<RunData>& runs) {
  const std::string steps = "env steps", secs = "wall seconds";
  std::vector<Curve> curves = {
      {"return_steps", "Return of the last 100 episodes", steps, "return(100)", "metrics", "env_steps", "mean_return_100"},
      {"return_seconds", "Return of the last 100 episodes, by time", secs, "return(100)", "metrics", "seconds",
       "mean_return_100"},
      {"eval_steps", "Deterministic evaluation", steps, "mean return", "evaluations", "env_steps", "eval_mean", true},
      {"eval_seconds", "Deterministic evaluation, by time", secs, "mean return", "evaluations", "seconds", "eval_mean",
       true},
      {"steps_per_second", "Env steps per second", secs, "steps/s", "metrics", "seconds", "steps_per_second"},
      {"replay_size", "Replay size", secs, "items", "metrics", "seconds", "replay_size"},
      {"inserts_per_second", "Replay inserts per second", secs, "transitions/s", "metrics", "seconds",
       "inserts_per_second"},
      {"samples_per_second", "Replay samples per second", secs, "transitions/s", "metrics", "seconds",
       "samples_per_second"},
      {"updates_per_second", "Learner updates per second", secs, "updates/s", "metrics", "seconds",
       "updates_per_second"},
      {"policy_lag", "Policy lag", secs, "versions", "metrics", "seconds", "policy_lag"},
      {"restarts", "Actor restarts", secs, "restarts", "metrics", "seconds", "actor_restarts"},
  };
  std::map<std::string, bool> learner;  // every metric of every run, sorted by name
  for (const RunData& r : runs) {
    for (const auto& [name, m] : r.learner) learner[name] = true;
  }
  for (const auto& [name, unused] : learner) {
    curves.push_back({id_of(name), name, steps, name.substr(name.find('/') + 1), "learner", "env_steps", name});
  }
  const auto groups = groups_of(runs);
  std::vector<Figure> figures;
  for (const Curve& c : curves) {
    Figure f = build(runs, groups, c);
    if (has_data(f)) figures.push_back(std::move(f));
  }
  return figures;
}

nlohmann::json write_report(const ReportOptions& o) {
  if (o.runs.empty()) throw std::runtime_error("ddsrl report needs at least one run folder");
  std::vector<RunData> runs;
  for (const std::string& dir : o.runs) runs.push_back(load_run(dir));
  const std::vector<Figure> figures = build_figures(runs);
  // Each file whole or not at all: a report interrupted while it renders leaves the old
  // file (or none), never a truncated page or an empty PNG. A destination that is not a
  // regular file (-o /dev/stdout, a FIFO, a link) is written through, as it was given.
  const auto write = [](const std::string& path, const std::string& bytes) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(path, ec);
    if (ec || !fs::exists(st) || fs::is_regular_file(st)) {
      core::io::write_file_atomic(path, std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      return;
    }
    std::ofstream out(path, std::ios::binary);
    out << bytes;
    if (!out) throw std::runtime_error(path + ": cannot be written");
  };
  // Never over a run folder's own files (-o RUN/metrics.csv, RUN/config.yaml, a checkpoint),
  // checked before anything is written: inside an input run folder an output may be new, or a
  // report's own (.html, .png), nothing else.
  std::vector<fs::path> run_dirs;
  for (const std::string& dir : o.runs) {
    std::error_code ec;
    run_dirs.push_back(fs::weakly_canonical(dir, ec));
  }
  std::vector<std::string> png_paths;  // figure i's
  for (const Figure& f : figures) {
    if (!o.png_dir.empty()) png_paths.push_back((fs::path(o.png_dir) / (f.id + ".png")).string());
  }
  std::vector<std::string> outputs = png_paths;
  outputs.push_back(o.out);
  for (const std::string& out : outputs) {
    std::error_code ec;  // /dev/stdout to a pipe has no canonical form: it is in no run folder either
    const fs::path where = fs::weakly_canonical(out, ec);
    if (ec) continue;
    const bool report_file = where.extension() == ".html" || where.extension() == ".png";
    const bool run_file = std::find(std::begin(kRunFiles), std::end(kRunFiles), where.filename()) != std::end(kRunFiles);
    for (const fs::path& dir : run_dirs) {
      const bool in_run = std::mismatch(dir.begin(), dir.end(), where.begin(), where.end()).first == dir.end();
      if (in_run && (run_file || (fs::exists(where, ec) && !report_file))) {
        throw std::runtime_error(out + ": is a file of a run folder this report reads; choose another output");
      }
    }
  }
  // The PNGs' folder made before the page is written: a --png that cannot be one (a file,
  // /dev/null) fails the report with nothing written.
  if (!o.png_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.png_dir, ec);
    if (!fs::is_directory(o.png_dir, ec)) throw std::runtime_error(o.png_dir + ": not a folder the PNGs can go in");
  }
  write(o.out, html_page(o, runs, figures));
  nlohmann::json pngs = nlohmann::json::array();
  if (!o.png_dir.empty()) {
    for (std::size_t i = 0; i < figures.size(); ++i) {
      write(png_paths[i], encode_png(render(figures[i], layout(figures[i], o.width, o.height))));
      pngs.push_back(png_paths[i]);
    }
  }
  nlohmann::json ids = nlohmann::json::array();
  for (const Figure& f : figures) ids.push_back(f.id);
  return {{"out", o.out}, {"figures", ids}, {"pngs", pngs}, {"runs", o.runs}};
}

}  // namespace ddsrl::report
