#include "core/signals.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>

namespace ddsrl::core {
namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}
extern "C" void exit_interrupted(int) { _exit(130); }

void on_sigint_and_sigterm(void (*handler)(int)) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}
}  // namespace

void exit_on_stop_signals() {
  // SIGTERM only: SIGINT keeps its default, death by the signal, which a shell shows as 130
  // too and which ends a script's loop on Ctrl-C (bash goes on when a child exits on it). A
  // signal ignored on entry (a background job of a script) stays ignored.
  struct sigaction old {};
  if (sigaction(SIGTERM, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) return;
  struct sigaction action {};
  action.sa_handler = exit_interrupted;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
}

void install_stop_handlers() { on_sigint_and_sigterm(on_stop_signal); }

bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }
int stop_signal() { return g_signal.load(); }

}  // namespace ddsrl::core
