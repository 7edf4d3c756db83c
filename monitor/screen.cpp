#include "monitor/screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace ddsrl::monitor {

namespace {

const char* const kReverse = "\033[7m";
const char* const kBold = "\033[1m";
const char* const kNormal = "\033[0m";

// A number as a person reads it in a column: 1234567 -> "1.23M", 0.0123 -> "0.0123", NaN -> "-".
std::string fmt(double v, int decimals = 0) {
  if (!std::isfinite(v)) return "-";
  char out[32];
  const double a = std::abs(v);
  if (a >= 1e9) {
    std::snprintf(out, sizeof out, "%.2fG", v / 1e9);
  } else if (a >= 1e6) {
    std::snprintf(out, sizeof out, "%.2fM", v / 1e6);
  } else if (a >= 1e5) {
    std::snprintf(out, sizeof out, "%.0fk", v / 1e3);
  } else {
    std::snprintf(out, sizeof out, "%.*f", decimals, v);
  }
  return out;
}

std::string short_number(double v) {
  if (!std::isfinite(v)) return "-";
  char out[32];
  std::snprintf(out, sizeof out, "%.4g", v);
  return out;
}

std::string uptime(double s) {
  char out[32];
  if (s < 60) {
    std::snprintf(out, sizeof out, "%.1fs", s);
  } else if (s < 3600) {
    std::snprintf(out, sizeof out, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  } else {
    std::snprintf(out, sizeof out, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  }
  return out;
}

// `text` cut or padded to `width`, left or right aligned.
std::string cell(const std::string& text, int width, bool right = false) {
  if (static_cast<int>(text.size()) >= width) return text.substr(0, static_cast<std::size_t>(width));
  const std::string pad(static_cast<std::size_t>(width) - text.size(), ' ');
  return right ? pad + text : text + pad;
}

std::string fit(std::string line, int width) {
  if (static_cast<int>(line.size()) > width) line.resize(static_cast<std::size_t>(std::max(0, width)));
  return line;
}

double sort_value(const RunRow& r, SortKey k) {
  switch (k) {
    case SortKey::kSteps: return r.env_steps;
    case SortKey::kRate: return r.steps_per_second;
    case SortKey::kReturn: return r.return_100;
    case SortKey::kEval: return r.eval;
    case SortKey::kVersion: return r.version;
    case SortKey::kUpdates: return r.updates_per_second;
    case SortKey::kRun: return 0;
  }
  return 0;
}

struct Column {
  const char* name;
  int width;
  bool right;
  SortKey key;
  bool sortable;
};

const Column kColumns[] = {
    {"RUN", 30, false, SortKey::kRun, true},          {"STATE", 9, false, SortKey::kRun, false},
    {"PROCS", 6, true, SortKey::kRun, false},         {"STEPS", 10, true, SortKey::kSteps, true},
    {"STEPS/S", 9, true, SortKey::kRate, true},       {"EPISODES", 9, true, SortKey::kRun, false},
    {"RET(100)", 9, true, SortKey::kReturn, true},    {"EVAL", 8, true, SortKey::kEval, true},
    {"VERSION", 8, true, SortKey::kVersion, true},    {"LAG", 4, true, SortKey::kRun, false},
    {"REPLAY", 8, true, SortKey::kRun, false},        {"INS/S", 8, true, SortKey::kRun, false},
    {"SMP/S", 8, true, SortKey::kRun, false},         {"UPD/S", 7, true, SortKey::kUpdates, true},
    {"IDLE", 5, true, SortKey::kRun, false},          {"RESTARTS", 9, true, SortKey::kRun, false},
};

std::vector<std::string> run_cells(const RunRow& r) {
  return {r.run,
          r.state,
          std::to_string(r.ready) + "/" + std::to_string(r.processes),
          fmt(r.env_steps),
          fmt(r.steps_per_second),
          fmt(r.episodes),
          fmt(r.return_100, 1),
          fmt(r.eval, 1),
          fmt(r.version),
          fmt(r.policy_lag),
          fmt(r.replay_size),
          fmt(r.inserts_per_second),
          fmt(r.samples_per_second),
          fmt(r.updates_per_second, 1),
          std::isfinite(r.idle_fraction) ? fmt(100 * r.idle_fraction) + "%" : "-",
          fmt(r.restarts)};
}

std::string row_text(const std::vector<std::string>& cells, SortKey sort, bool header) {
  std::string line = " ";
  for (std::size_t i = 0; i < cells.size(); ++i) {
    std::string text = cells[i];
    if (header && kColumns[i].sortable && kColumns[i].key == sort) text += "*";
    line += cell(text, kColumns[i].width, kColumns[i].right) + " ";
  }
  return line;
}

}  // namespace

const char* sort_name(SortKey key) {
  switch (key) {
    case SortKey::kRun: return "run";
    case SortKey::kSteps: return "steps";
    case SortKey::kRate: return "steps/s";
    case SortKey::kReturn: return "return(100)";
    case SortKey::kEval: return "eval";
    case SortKey::kVersion: return "version";
    case SortKey::kUpdates: return "updates/s";
  }
  return "?";
}

SortKey next(SortKey key) { return static_cast<SortKey>((static_cast<int>(key) + 1) % 7); }

void sort_runs(std::vector<RunRow>& runs, ScreenState& st) {
  std::stable_sort(runs.begin(), runs.end(), [&](const RunRow& a, const RunRow& b) {
    if (st.sort == SortKey::kRun) return st.descending ? a.run > b.run : a.run < b.run;
    const double va = sort_value(a, st.sort), vb = sort_value(b, st.sort);
    // Unknown values last, whichever the direction.
    if (std::isnan(va) != std::isnan(vb)) return std::isnan(vb);
    if (va == vb) return a.run < b.run;
    return st.descending ? va > vb : va < vb;
  });
  const bool there = std::any_of(runs.begin(), runs.end(), [&](const RunRow& r) { return r.run == st.selected; });
  if (!there || !st.chosen) st.selected = runs.empty() ? "" : runs.front().run;
}

void move_selection(const std::vector<RunRow>& runs, ScreenState& st, int by) {
  if (runs.empty()) return;
  int at = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].run == st.selected) at = static_cast<int>(i);
  }
  at = std::clamp(at + by, 0, static_cast<int>(runs.size()) - 1);
  st.selected = runs[static_cast<std::size_t>(at)].run;
  st.chosen = true;
}

std::vector<std::string> render(const std::vector<RunRow>& runs, const ScreenState& st) {
  std::vector<std::string> lines;
  const int w = std::max(20, st.width);
  const std::time_t now = std::time(nullptr);
  char clock[16];
  std::strftime(clock, sizeof clock, "%H:%M:%S", std::localtime(&now));
  lines.push_back(kBold + fit("ddsrl top  " + st.title + "  " + std::to_string(runs.size()) + " run" +
                                  (runs.size() == 1 ? "" : "s") + "  " + clock + "   sort: " + sort_name(st.sort) +
                                  (st.descending ? " (descending)" : " (ascending)"),
                              w) +
                  kNormal);
  if (st.keys) lines.push_back(fit("keys: up/down (j/k) select a run   s: next sort column   r: reverse   q: quit", w));
  std::vector<std::string> head;
  for (const Column& c : kColumns) head.push_back(c.name);
  lines.push_back(kBold + fit(row_text(head, st.sort, true), w) + kNormal);
  const RunRow* selected = nullptr;
  if (runs.empty()) lines.push_back(fit(" (no run heard yet: waiting for Status heartbeats)", w));
  for (const RunRow& r : runs) {
    const bool sel = r.run == st.selected;
    std::string text = fit(row_text(run_cells(r), st.sort, false), w);
    if (sel) {
      selected = &r;
      text[0] = '>';
      text = kReverse + text + kNormal;
    }
    lines.push_back(text);
  }
  if (selected) {
    const RunRow& r = *selected;
    lines.push_back("");
    lines.push_back(kBold + fit("run " + r.run + ": " + std::to_string(r.processes) + " processes, heard " +
                                    uptime(r.heard) + " ago",
                                w) +
                    kNormal);
    lines.push_back(fit(" " + cell("PROCESS", 12) + cell("STATE", 10) + cell("INCARNATION", 12, true) +
                            cell("RESTARTS", 9, true) + cell("UPTIME", 9, true) + cell("STEPS", 10, true) +
                            cell("VERSION", 9, true) + cell("HEARD", 8, true) + "  STOPPED BY",
                        w));
    for (const ProcessRow& p : r.rows) {
      lines.push_back(fit(" " + cell(p.key, 12) + cell(p.state, 10) + cell(std::to_string(p.incarnation), 12, true) +
                              cell(fmt(p.restarts), 9, true) + cell(uptime(p.uptime), 9, true) +
                              cell(fmt(p.env_steps), 10, true) + cell(fmt(p.policy_version), 9, true) +
                              cell(uptime(p.heard), 8, true) + "  " + p.stop,
                          w));
    }
    std::string rejected = " rejected:";
    if (r.rejected.empty()) rejected += " none";
    for (const auto& [why, n] : r.rejected) rejected += " " + why + " " + fmt(n);
    lines.push_back(fit(rejected, w));
    // The learner's metrics, wrapped.
    std::string line = " learner: updates/s " + fmt(r.updates_per_second, 1) + "  idle " +
                       (std::isfinite(r.idle_fraction) ? fmt(100 * r.idle_fraction) + "%" : "-");
    for (const core::Metric& m : r.losses) {
      const std::string item = "  " + m.name.substr(m.name.find('/') + 1) + " " + short_number(m.value);
      if (static_cast<int>(line.size() + item.size()) > w) {
        lines.push_back(line);
        line = "         ";
      }
      line += item;
    }
    lines.push_back(fit(line, w));
  }
  if (static_cast<int>(lines.size()) > st.height) lines.resize(static_cast<std::size_t>(std::max(1, st.height)));
  return lines;
}

std::string plain_text(std::vector<RunRow> runs, ScreenState st) {
  sort_runs(runs, st);
  st.height = 1 << 20;
  st.keys = false;  // nothing reads keys there
  std::string out;
  for (std::string line : render(runs, st)) {
    std::string clean;
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '\033') {
        while (i < line.size() && line[i] != 'm') ++i;
        continue;
      }
      clean += line[i];
    }
    out += clean + "\n";
  }
  return out;
}

}  // namespace ddsrl::monitor
