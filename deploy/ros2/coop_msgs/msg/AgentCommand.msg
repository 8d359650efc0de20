# What agent `agent_id` applies over cycle `cycle` (coop's coop_AgentCommand), for at most expiry_s after it arrives.
# Mirrored on /coop/agent_command.
int32 COMMAND_VELOCITY=0      # joint rates (the kinematic model)
int32 COMMAND_TORQUE=1
int32 COMMAND_STOP=2
int32 COMMAND_ACCELERATION=3  # the dynamic NMPC's input
uint32 agent_id
uint32 cycle
float64 stamp_s
int32 mode                    # one of the COMMAND_ constants
float64[<=12] values
float64 expiry_s
string<=16 sender             # agent-<id> or cnmpc
