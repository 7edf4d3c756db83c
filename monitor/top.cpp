#include "monitor/top.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "core/dds/participant.hpp"
#include "core/data_files.hpp"
#include "core/log.hpp"
#include "core/signals.hpp"
#include "monitor/fleet_view.hpp"
#include "monitor/screen.hpp"
#include "monitor/terminal.hpp"

namespace ddsrl::monitor {

namespace {

constexpr auto kFrame = std::chrono::milliseconds(500);
// With DDS Security, a handshake of top's participant open this long is Fast DDS 2.9's stall
// (README "Security": handshakes end within about 2 s or never), and top would never see that
// process: it joins again with a new participant (a new handshake with everyone). Each rejoin
// doubles the wait before the next, up to kRejoinAtMost, so that a peer that never answers
// (hostile, or stuck) does not make every fleet process shake hands anew every few seconds.
// What it has seen stays on the screen meanwhile.
constexpr auto kRejoinAfter = std::chrono::seconds(5);
constexpr auto kRejoinAtMost = std::chrono::seconds(80);

void take_all(core::dds::Reader<msg::Status>& reader, FleetView& view) {
  msg::Status s;
  while (reader.take(s)) view.take(s);
}

}  // namespace

int top(const TopOptions& o) {
  const std::string qos = o.qos.empty() ? core::data_file("qos/default.xml") : o.qos;
  ScreenState state;
  state.title = "domain " + std::to_string(o.domain) + (o.run.empty() ? "" : ", run " + o.run);
  // The Terminal first: without one (and without --once) there is nothing to do.
  std::unique_ptr<Terminal> term;
  if (!o.once) term = std::make_unique<Terminal>();
  core::install_stop_handlers();
  // Partition "*" matches every run's partition: all runs of the domain.
  core::dds::ParticipantOptions po{.qos_file = qos, .domain = o.domain, .run = o.run, .name = "top", .all_runs = o.run.empty()};
  po.security = o.security;
  po.identity = "monitor";
  core::dds::Signal signal;
  std::unique_ptr<core::dds::Participant> participant;
  std::unique_ptr<core::dds::Reader<msg::Status>> reader;  // declared after: destroyed first
  auto join = [&] {
    reader.reset();
    participant = std::make_unique<core::dds::Participant>(po);
    reader = participant->reader<msg::Status>(core::dds::profile::kStatusReader, &signal);
  };
  join();
  int rejoins = 0;
  Clock::time_point joined = Clock::now(), checked = joined;
  // Whether it joined again (see kRejoinAfter); checks once a second.
  auto rejoin_if_stalled = [&] {
    if (o.security.empty() || Clock::now() - checked < std::chrono::seconds(1)) return false;
    checked = Clock::now();
    const auto wait = std::min<Clock::duration>(kRejoinAfter * (1 << std::min(rejoins, 4)), kRejoinAtMost);
    if (Clock::now() - joined < wait) return false;
    const std::string stall = participant->handshake_stall(kRejoinAfter);
    if (stall.empty()) return false;
    if (o.once) core::log::warn() << stall;  // not on the screen it draws
    join();
    joined = Clock::now();
    ++rejoins;
    return true;
  };
  FleetView view;
  if (o.once) {
    const auto until = Clock::now() + std::chrono::milliseconds(static_cast<long>(o.seconds * 1000));
    std::uint64_t seen = 0;
    while (Clock::now() < until && !core::stop_requested()) {
      signal.wait_until(seen, std::min(until, Clock::now() + std::chrono::milliseconds(50)));
      take_all(*reader, view);
      rejoin_if_stalled();
    }
    std::vector<RunRow> runs = view.snapshot();
    if (o.json) {
      sort_runs(runs, state);
      std::cout << to_json(runs).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << std::endl;
    } else {
      std::cout << plain_text(runs, state) << std::flush;
    }
    return core::stop_requested() ? 130 : 0;
  }
  auto next_frame = Clock::now();
  bool dirty = true;
  std::vector<RunRow> runs;
  const std::string title = state.title;
  while (!core::stop_requested()) {
    take_all(*reader, view);
    if (rejoin_if_stalled()) {
      state.title = title + " (joined again after a stalled DDS Security handshake: " + std::to_string(rejoins) + ")";
      dirty = true;
    }
    if (Clock::now() >= next_frame) {
      runs = view.snapshot();
      next_frame = Clock::now() + kFrame;
      dirty = true;
    }
    if (dirty) {
      term->size(state.width, state.height);
      sort_runs(runs, state);
      term->draw(render(runs, state));
      dirty = false;
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_frame - Clock::now()).count();
    const int key = term->read_key(static_cast<int>(std::clamp<long>(wait, 0, 50)));
    switch (key) {
      case 'q':
      case 'Q':
        return 0;
      case 's':
        state.sort = next(state.sort);
        dirty = true;
        break;
      case 'r':
        state.descending = !state.descending;
        dirty = true;
        break;
      case 'j':
      case Terminal::kDown:
        sort_runs(runs, state);
        move_selection(runs, state, 1);
        dirty = true;
        break;
      case 'k':
      case Terminal::kUp:
        sort_runs(runs, state);
        move_selection(runs, state, -1);
        dirty = true;
        break;
      default:
        break;
    }
  }
  return 130;  // the loop ends only on the stop flag
}

}  // namespace ddsrl::monitor
