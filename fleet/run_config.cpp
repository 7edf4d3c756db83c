#include "fleet/run_config.hpp"

#include "core/config.hpp"

namespace ddsrl::fleet {

RunConfig read_config(const std::string& path, const std::vector<std::string>& overrides) {
  core::ConfigNode root = core::ConfigNode::load_file(path);
  root.apply_overrides(overrides);
  RunConfig c;
  c.env_id = root.required_text("env");
  for (const auto& [k, v] : root.string_map("env_options")) c.env_options.push_back(k + "=" + v);
  c.algorithm = root.choice("algorithm", "ppo", {"ppo", "a2c", "trpo", "dqn"});
  const bool dqn = c.algorithm == "dqn";
  c.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, 1L << 62));
  c.envs = static_cast<int>(root.integer("envs", 8, 1, 4096));

  core::ConfigNode& stop = root.child("stop");
  c.stop_env_steps = stop.integer("env_steps", 100000, 1, 1L << 40);
  if (stop.has("target_return")) c.stop_target_return = stop.number("target_return", 0, -1e12, 1e12);
  c.stop_seconds = stop.number("seconds", 0, 0, 1e7);

  core::ConfigNode& eval = root.child("eval");
  c.eval_episodes = static_cast<int>(eval.integer("episodes", 20, 1, 100000));
  c.eval_every = eval.integer("every", c.stop_target_return ? 10000 : 0, 0, 1L << 40);

  core::ConfigNode& policy = root.child("policy");
  c.policy.hidden.clear();
  for (long h : policy.integers("hidden", dqn ? std::vector<long>{256, 256} : std::vector<long>{64, 64}, 1, 1 << 16)) {
    c.policy.hidden.push_back(static_cast<int>(h));
  }
  c.policy.activation =
      core::nn::activation_from_string(policy.choice("activation", dqn ? "relu" : "tanh", {"tanh", "relu"}));
  c.policy.init_log_std = static_cast<float>(policy.number("init_log_std", 0.0, -20, 5));
  c.policy.normalize_obs = policy.flag("normalize_obs", false);
  c.normalize_reward = policy.flag("normalize_reward", false);

  core::ConfigNode& p = root.child("ppo");
  learner::PpoConfig& o = c.ppo;
  const long ppo_steps = p.integer("n_steps", 32, 1, 1 << 20);
  o.gamma = static_cast<float>(p.number("gamma", o.gamma, 0, 1));
  o.gae_lambda = static_cast<float>(p.number("gae_lambda", o.gae_lambda, 0, 1));
  o.epochs = static_cast<int>(p.integer("epochs", o.epochs, 1, 10000));
  o.minibatch_size = static_cast<int>(p.integer("minibatch_size", o.minibatch_size, 1, 1 << 24));
  o.clip_range = static_cast<float>(p.number("clip_range", o.clip_range, 0, 10));
  o.anneal_clip = p.flag("anneal_clip", o.anneal_clip);
  o.clip_value = p.flag("clip_value", o.clip_value);
  o.ent_coef = static_cast<float>(p.number("ent_coef", o.ent_coef, 0, 10));
  o.vf_coef = static_cast<float>(p.number("vf_coef", o.vf_coef, 0, 100));
  o.max_grad_norm = static_cast<float>(p.number("max_grad_norm", o.max_grad_norm, 1e-9, 1e9));
  o.learning_rate = static_cast<float>(p.number("learning_rate", o.learning_rate, 1e-12, 10));
  o.anneal_lr = p.flag("anneal_lr", o.anneal_lr);
  o.normalize_advantage = p.flag("normalize_advantage", o.normalize_advantage);
  o.target_kl = static_cast<float>(p.number("target_kl", o.target_kl, -1, 100));
  o.adam_eps = static_cast<float>(p.number("adam_eps", o.adam_eps, 1e-12, 1));

  core::ConfigNode& a = root.child("a2c");
  learner::A2cConfig& ac = c.a2c;
  const long a2c_steps = a.integer("n_steps", 5, 1, 1 << 20);
  ac.gamma = static_cast<float>(a.number("gamma", ac.gamma, 0, 1));
  ac.gae_lambda = static_cast<float>(a.number("gae_lambda", ac.gae_lambda, 0, 1));
  ac.ent_coef = static_cast<float>(a.number("ent_coef", ac.ent_coef, 0, 10));
  ac.vf_coef = static_cast<float>(a.number("vf_coef", ac.vf_coef, 0, 100));
  ac.max_grad_norm = static_cast<float>(a.number("max_grad_norm", ac.max_grad_norm, 1e-9, 1e9));
  ac.learning_rate = static_cast<float>(a.number("learning_rate", ac.learning_rate, 1e-12, 10));
  ac.anneal_lr = a.flag("anneal_lr", ac.anneal_lr);
  ac.normalize_advantage = a.flag("normalize_advantage", ac.normalize_advantage);
  ac.use_rmsprop = a.choice("optimizer", "rmsprop", {"rmsprop", "adam"}) == "rmsprop";
  ac.rms_alpha = static_cast<float>(a.number("rms_alpha", ac.rms_alpha, 0, 1));
  ac.rms_eps = static_cast<float>(a.number("rms_eps", ac.rms_eps, 1e-12, 1));
  core::ConfigNode& t = root.child("trpo");
  learner::TrpoConfig& tc = c.trpo;
  const long trpo_steps = t.integer("n_steps", 512, 1, 1 << 20);
  tc.gamma = static_cast<float>(t.number("gamma", tc.gamma, 0, 1));
  tc.gae_lambda = static_cast<float>(t.number("gae_lambda", tc.gae_lambda, 0, 1));
  tc.max_kl = static_cast<float>(t.number("max_kl", tc.max_kl, 1e-9, 10));
  tc.cg_iterations = static_cast<int>(t.integer("cg_iterations", tc.cg_iterations, 1, 1000));
  tc.cg_damping = static_cast<float>(t.number("cg_damping", tc.cg_damping, 0, 10));
  tc.line_search_shrink = static_cast<float>(t.number("line_search_shrink", tc.line_search_shrink, 0.01, 0.99));
  tc.line_search_steps = static_cast<int>(t.integer("line_search_steps", tc.line_search_steps, 1, 100));
  tc.critic_epochs = static_cast<int>(t.integer("critic_epochs", tc.critic_epochs, 0, 10000));
  tc.critic_minibatch = static_cast<int>(t.integer("critic_minibatch", tc.critic_minibatch, 1, 1 << 24));
  tc.critic_learning_rate = static_cast<float>(t.number("critic_learning_rate", tc.critic_learning_rate, 1e-12, 10));
  tc.normalize_advantage = t.flag("normalize_advantage", tc.normalize_advantage);
  c.n_steps = static_cast<int>(c.algorithm == "a2c" ? a2c_steps : c.algorithm == "trpo" ? trpo_steps : ppo_steps);

  core::ConfigNode& q = root.child("dqn");
  learner::DqnConfig& l = c.dqn;
  l.gamma = static_cast<float>(q.number("gamma", l.gamma, 0, 1));
  l.learning_rate = static_cast<float>(q.number("learning_rate", l.learning_rate, 1e-12, 10));
  l.batch_size = static_cast<int>(q.integer("batch_size", l.batch_size, 1, 1 << 20));
  l.double_q = q.flag("double_q", l.double_q);
  l.dueling = q.flag("dueling", l.dueling);
  l.huber_delta = static_cast<float>(q.number("huber_delta", l.huber_delta, 1e-9, 1e9));
  l.target_update_every = static_cast<int>(q.integer("target_update_every", l.target_update_every, 1, 1 << 30));
  l.tau = static_cast<float>(q.number("tau", l.tau, 1e-9, 1));
  l.max_grad_norm = static_cast<float>(q.number("max_grad_norm", l.max_grad_norm, 1e-9, 1e9));
  l.per_beta_start = static_cast<float>(q.number("per_beta_start", l.per_beta_start, 0, 1));
  c.n_step = static_cast<int>(q.integer("n_step", c.n_step, 1, 1000));
  c.buffer_size = q.integer("buffer_size", c.buffer_size, 1, 1L << 32);
  c.learning_starts = q.integer("learning_starts", c.learning_starts, 1, 1L << 32);
  c.sampler = q.choice("sampler", c.sampler, {"uniform", "prioritized"});
  c.priority_exponent = q.number("priority_exponent", c.priority_exponent, 0, 1);
  c.samples_per_insert = q.number("samples_per_insert", c.samples_per_insert, 1e-6, 1e6);
  c.error_buffer = q.number("error_buffer", c.error_buffer, 0, 1e12);
  c.epsilon_start = static_cast<float>(q.number("epsilon_start", c.epsilon_start, 0, 1));
  c.epsilon_end = static_cast<float>(q.number("epsilon_end", c.epsilon_end, 0, 1));
  c.epsilon_fraction = static_cast<float>(q.number("epsilon_fraction", c.epsilon_fraction, 0, 1));
  c.output_gain = q.number("output_gain", c.output_gain, 0, 100);
  c.scale_obs = q.flag("scale_obs", c.scale_obs);
  core::ConfigNode& f = root.child("fleet");
  FleetConfig& fc = c.fleet;
  fc.actors = static_cast<int>(f.integer("actors", fc.actors, 1, 256));
  fc.envs_per_actor = static_cast<int>(f.integer("envs_per_actor", 0, 0, 4096));
  fc.publish_every = static_cast<int>(f.integer("publish_every", dqn ? 10 : 1, 1, 1 << 30));
  fc.max_policy_lag = static_cast<int>(f.integer("max_policy_lag", fc.max_policy_lag, 0, 1000));
  fc.chunk_steps = static_cast<int>(f.integer("chunk_steps", fc.chunk_steps, 1, 1 << 16));
  fc.inflight = static_cast<int>(f.integer("inflight", dqn ? 4 : 2, 1, 256));
  fc.apex_epsilon = f.flag("apex_epsilon", fc.apex_epsilon);
  fc.queue_capacity = static_cast<int>(f.integer("queue_capacity", 0, 0, 1 << 20));
  fc.ready_seconds = f.number("ready_seconds", fc.ready_seconds, 1, 3600);
  if (c.learning_starts > c.buffer_size) {
    throw core::ConfigError(path + ": dqn.learning_starts exceeds dqn.buffer_size: learning could never start");
  }
  root.expect_all_used();
  c.resolved_yaml = root.dump();
  return c;
}

core::nn::MlpSpec q_network_spec(const RunConfig& c, int obs_dim, int num_actions) {
  core::nn::MlpSpec net;
  net.sizes.push_back(obs_dim);
  for (int h : c.policy.hidden) net.sizes.push_back(h);
  net.sizes.push_back(num_actions + (c.dqn.dueling ? 1 : 0));
  net.hidden = c.policy.activation;
  return net;
}

replay::TableOptions dqn_table_options(const RunConfig& c, const std::string& config_path, int batches_in_flight) {
  replay::TableOptions t;
  t.name = "replay";
  t.capacity = static_cast<std::size_t>(c.buffer_size);
  t.sampler = c.sampler;
  t.priority_exponent = c.priority_exponent;
  t.seed = c.seed + 2;
  t.rate_limiter.min_size_to_sample = c.learning_starts;
  t.rate_limiter.samples_per_insert = c.samples_per_insert;
  // Whole batches must never deadlock against inserts: 2 * buffer >= spi + batches waiting.
  const double waiting = static_cast<double>(c.dqn.batch_size) * batches_in_flight;
  const double minimum_buffer = (c.samples_per_insert + waiting) / 2.0 + 1.0;
  t.rate_limiter.error_buffer = c.error_buffer > 0 ? c.error_buffer : c.samples_per_insert + waiting;
  if (t.rate_limiter.error_buffer < minimum_buffer) {
    throw core::ConfigError(config_path + ": dqn.error_buffer must be at least (samples_per_insert + batch_size x " +
                            std::to_string(batches_in_flight) + ") / 2 + 1 = " + std::to_string(minimum_buffer) +
                            " or whole batches could deadlock");
  }
  return t;
}

}  // namespace ddsrl::fleet
