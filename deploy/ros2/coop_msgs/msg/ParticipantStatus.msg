# A coop participant's lifecycle and counters (coop's coop_ParticipantStatus). Mirrored on /coop/participant_status.
int32 LIFECYCLE_STARTING=0
int32 LIFECYCLE_READY=1
int32 LIFECYCLE_RUNNING=2
int32 LIFECYCLE_STOPPED=3
int32 LIFECYCLE_FINISHED=4
int32 LIFECYCLE_FAILED=5
string<=32 name
int32 state                 # one of the LIFECYCLE_ constants
uint32 last_cycle
float64 last_solve_ms
uint32 fallbacks
uint32 dropped_samples      # received but invalid
uint32 deadline_misses
string<=128 detail
