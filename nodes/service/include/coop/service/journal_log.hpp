#pragma once
// A participant's log lines when its stderr is the journal (a systemd unit's StandardError=journal): the
// journal stamps the time and the unit, so a line is "<priority>message", the syslog priority in the
// prefix systemd reads (sd-daemon(3)): `journalctl -u coop-agent@1 -p warning` then shows warnings and errors.
#include <string>

namespace coop::service {

/// Whether stderr is the stream $JOURNAL_STREAM names (its "device:inode"), as systemd sets it for a unit.
bool stderr_is_journal();
/// The prefix of a line at spdlog level `level` (0 trace ... 5 critical, 6 off): "<7>" debug ... "<2>" critical.
std::string journal_priority_prefix(int level);
/// When stderr is the journal: every spdlog line becomes "<priority>message" (no time, no level name). Else nothing.
void use_journal_format_when_on_journal();

}  // namespace coop::service
