// The process's stop flag: SIGINT and SIGTERM set it (async-signal-safe), loops poll it. Every
// long-running command (the roles, the launcher) installs the handlers once at start.
#pragma once

namespace ddsrl::core {

void install_stop_handlers();
// Until install_stop_handlers(): SIGTERM ends the process at once with status 130 (the help's
// "interrupted"), not by the signal (which a shell shows as 143); SIGINT keeps its default,
// which a shell shows as 130 and which ends a script's loop. For the short commands that poll
// no flag (eval, train, env, bench env); installed first thing in main(). A SIGTERM ignored
// on entry stays ignored.
void exit_on_stop_signals();
bool stop_requested();
void request_stop();
// The signal that set the flag (SIGINT, SIGTERM), 0 when none did (not yet, or request_stop()).
int stop_signal();

}  // namespace ddsrl::core
