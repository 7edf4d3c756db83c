#include "replay/replay_service.hpp"

#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

namespace ddsrl::replay {

using Clock = std::chrono::steady_clock;

namespace {
// How many chunks one loop iteration takes before it serves requests again: bounds the
// latency a burst of experience adds to sample replies.
constexpr int kChunksPerIteration = 16;
}  // namespace

ReplayService::ReplayService(ReplayServiceOptions options)
    : options_(std::move(options)), ingest_(options_.n_step, options_.gamma) {
  for (const TableOptions& t : options_.tables) tables_.push_back(std::make_unique<Table>(t));
  participant_ = std::make_unique<core::dds::Participant>(options_.dds);
  link_ = std::make_unique<core::NodeLink>(*participant_, options_.id, &signal_);
  experience_ = participant_->reader<msg::Experience>(core::dds::profile::kExperienceReader, &signal_);
  requests_ = participant_->reader<msg::SampleRequest>(core::dds::profile::kRequestReader, &signal_);
  priorities_ = participant_->reader<msg::Priorities>(core::dds::profile::kRequestReader, &signal_);
  replies_ = participant_->writer<msg::SampleReply>(core::dds::profile::kReplyWriter);
}

ReplayService::~ReplayService() = default;

int ReplayService::run() {
  std::uint64_t seen = 0;
  bool stopping = false;
  while (!stopping && !core::stop_requested()) {
    stopping = link_->take_commands([this](const std::string& path) { checkpoint(path); });
    msg::Priorities p;
    while (priorities_->take(p)) apply_priorities(p);
    msg::SampleRequest request;
    while (requests_->take(request)) waiting_.push_back(request);
    insert_pending();
    take_experience();
    insert_pending();
    serve_requests();
    link_->heartbeat("ready", [&](msg::Status& s) {
      s.env_steps(steps_);
      s.counters(counters());
    });
    signal_.wait_until(seen, Clock::now() + std::chrono::milliseconds(50));
  }
  link_->heartbeat("stopping", [&](msg::Status& s) { s.counters(counters()); }, true);
  return 0;
}

void ReplayService::take_experience() {
  msg::Experience chunk;
  for (int i = 0; i < kChunksPerIteration; ++i) {
    // Back-pressure: leave chunks in DDS while anything built is still waiting to go in.
    if (!pending_.empty()) return;
    if (options_.queue && queue_.size() >= options_.queue_capacity) return;
    if (!experience_->take(chunk)) return;
    const std::string why = validate_chunk(chunk, options_.expect);
    if (!why.empty()) {
      ++rejected_[why];
      continue;
    }
    accept(chunk);
  }
}

void ReplayService::accept(msg::Experience& c) {
  ++chunks_;
  ++chunks_from_[c.index()];
  steps_ += c.reward().size();
  if (options_.queue) {
    queue_.push_back(std::move(c));  // the caller's buffer is refilled by the next take
    return;
  }
  ready_.clear();
  ingest_.add(c, ready_);
  for (Transition& t : ready_) pending_.push_back(std::move(t));
}

void ReplayService::insert_pending() {
  while (!pending_.empty()) {
    while (pending_table_ < tables_.size()) {
      // Every table but the last gets a copy; the last takes the item itself.
      Table& table = *tables_[pending_table_];
      const bool inserted = pending_table_ + 1 == tables_.size() ? table.try_move_in(pending_.front())
                                                                 : table.try_insert(pending_.front());
      if (!inserted) return;
      ++pending_table_;
    }
    pending_.pop_front();
    pending_table_ = 0;
  }
}

void ReplayService::serve_requests() {
  std::vector<SampledItem> items;
  // A reply written before the learner's reader matched would be lost (volatile topic).
  if (replies_->matched() == 0) return;
  while (!waiting_.empty()) {
    msg::SampleRequest& r = waiting_.front();
    if (r.run() != options_.expect.run || r.batch_size() == 0) {
      ++rejected_["bad_request"];
      waiting_.pop_front();
      continue;
    }
    if (r.table() == "queue" && options_.queue) {
      if (queue_.empty()) return;  // long poll: answered when a chunk arrives
      msg::SampleReply reply;
      core::stamp(options_.id, reply);
      reply.request_id(r.request_id());
      reply.learner_index(r.index());
      reply.learner_incarnation(r.incarnation());
      reply.table("queue");
      reply.obs_dim(static_cast<std::uint32_t>(options_.expect.obs_dim));
      reply.action_dim(static_cast<std::uint32_t>(options_.expect.action_dim));
      while (!queue_.empty() && reply.chunks().size() < r.batch_size()) {
        reply.chunks().push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
      reply.table_size(static_cast<long long>(queue_.size()));
      replies_->write(reply, Clock::now() + std::chrono::seconds(5));
      ++requests_served_;
      waiting_.pop_front();
      continue;
    }
    Table* table = nullptr;
    for (auto& t : tables_) {
      if (t->options().name == r.table()) table = t.get();
    }
    if (table == nullptr) {
      ++rejected_["unknown_table"];
      waiting_.pop_front();
      continue;
    }
    items.clear();
    if (!table->try_sample(r.batch_size(), items)) return;  // the rate limiter says wait
    reply_transitions(r, *table, items);
    ++requests_served_;
    waiting_.pop_front();
  }
}

void ReplayService::reply_transitions(const msg::SampleRequest& r, Table& table, std::vector<SampledItem>& items) {
  msg::SampleReply reply;
  core::stamp(options_.id, reply);
  reply.request_id(r.request_id());
  reply.learner_index(r.index());
  reply.learner_incarnation(r.incarnation());
  reply.table(table.options().name);
  reply.obs_dim(static_cast<std::uint32_t>(options_.expect.obs_dim));
  reply.action_dim(static_cast<std::uint32_t>(options_.expect.action_dim));
  reply.table_size(static_cast<long long>(table.size()));
  for (const SampledItem& s : items) {
    reply.keys().push_back(s.key);
    reply.probabilities().push_back(s.probability);
    reply.obs().insert(reply.obs().end(), s.item.obs.begin(), s.item.obs.end());
    reply.action().insert(reply.action().end(), s.item.action.begin(), s.item.action.end());
    reply.reward().push_back(s.item.reward);
    reply.next_obs().insert(reply.next_obs().end(), s.item.next_obs.begin(), s.item.next_obs.end());
    reply.discount().push_back(s.item.discount);
  }
  replies_->write(reply, Clock::now() + std::chrono::seconds(5));
}

void ReplayService::apply_priorities(const msg::Priorities& p) {
  if (p.run() != options_.expect.run || p.keys().size() != p.priorities().size()) {
    ++rejected_["bad_priorities"];
    return;
  }
  for (auto& t : tables_) {
    if (t->options().name != p.table()) continue;
    try {
      t->update_priorities(std::vector<core::Key>(p.keys().begin(), p.keys().end()), p.priorities());
    } catch (const std::invalid_argument&) {
      ++rejected_["bad_priorities"];
    }
    return;
  }
  ++rejected_["unknown_table"];
}

void ReplayService::checkpoint(const std::string& path) {
  for (auto& t : tables_) {
    const std::string file = path + "." + t->options().name + ".table";
    std::ofstream out(file, std::ios::binary);
    t->save(out);
    if (!out) std::cerr << "replay: could not write the checkpoint " << file << '\n';
  }
}

std::string ReplayService::counters() const {
  nlohmann::json c;
  c["chunks"] = chunks_;
  c["steps"] = steps_;
  c["requests_served"] = requests_served_;
  c["requests_waiting"] = waiting_.size();
  c["stream_breaks"] = ingest_.stream_breaks();
  nlohmann::json from = nlohmann::json::object();
  for (const auto& [actor, n] : chunks_from_) from[std::to_string(actor)] = n;
  c["chunks_from"] = from;
  c["pending"] = pending_.size();
  std::uint64_t rejected = 0;
  for (const auto& [why, n] : rejected_) {
    c["rejected_" + why] = n;
    rejected += n;
  }
  c["rejected"] = rejected;
  std::size_t size = queue_.size();
  for (const auto& t : tables_) {
    size = std::max(size, t->size());
    c["table_" + t->options().name] = {{"size", t->size()}, {"inserts", t->inserts()}, {"samples", t->samples()}};
  }
  c["size"] = size;
  return c.dump();
}

}  // namespace ddsrl::replay
