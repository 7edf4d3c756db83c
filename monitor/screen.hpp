// The text of `ddsrl top`'s screen from a snapshot (monitor/fleet_view.hpp): a header, one
// line per run (sortable by a column, the selected run in reverse video), and the selected
// run's processes, rejections and learner metrics. Pure: lines in, lines out, so tests can
// read what a person would see.
#pragma once

#include <string>
#include <vector>

#include "monitor/fleet_view.hpp"

namespace ddsrl::monitor {

// The columns a run list can be sorted by, in the order the 's' key cycles through them.
enum class SortKey { kRun, kSteps, kRate, kReturn, kEval, kVersion, kUpdates };
const char* sort_name(SortKey key);
SortKey next(SortKey key);

struct ScreenState {
  SortKey sort = SortKey::kRate;
  bool descending = true;
  std::string selected;  // a run's name; empty: the first
  // Whether a person moved the selection. Until then it follows the first row, so a run heard
  // before the others (a hand-started actor) does not keep it once a faster run shows up.
  bool chosen = false;
  int width = 120, height = 40;
  std::string title;     // "domain 7"
  bool keys = true;      // the line of keys: a screen's, not --once's plain text
};

// Orders `runs` as the state says. `selected` becomes the first run unless a person chose one
// (move_selection) that is still there.
void sort_runs(std::vector<RunRow>& runs, ScreenState& state);
// Moves the selection `by` runs down (negative: up), within the list; from then on it stays on
// that run whatever the order.
void move_selection(const std::vector<RunRow>& runs, ScreenState& state, int by);

// At most state.height lines of at most state.width visible characters (escape codes for the
// selection's reverse video aside).
std::vector<std::string> render(const std::vector<RunRow>& runs, const ScreenState& state);

// A snapshot as plain text (`ddsrl top --once`): the screen without escape codes.
std::string plain_text(std::vector<RunRow> runs, ScreenState state);

}  // namespace ddsrl::monitor
