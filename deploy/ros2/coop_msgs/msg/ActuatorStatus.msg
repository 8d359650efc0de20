# What a robot's actuator did in one cycle (coop's coop_ActuatorStatus): the newest command on the wire, its safety
# state, the device path's latencies and counters. Mirrored on /coop/actuator_status.
uint32 agent_id
uint32 state_cycle
uint32 command_cycle
bool applied
uint32 rates_cycle
float64[<=12] applied_rates
float64 stamp_s
string<=16 safety             # waiting, driving, stale, estop
float64 frame_to_state_ms
float64 command_to_wire_ms
uint64 arm_transactions
uint64 arm_timeouts
uint64 arm_failed_reads
uint64 arm_bad_checksums
uint64 arm_resync_bytes
uint64 base_transactions
uint64 base_missed_replies
uint64 commands_taken
uint64 commands_rejected
string<=128 detail
