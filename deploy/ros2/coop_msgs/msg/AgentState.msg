# One agent's state at the start of cycle `cycle` (coop's coop_AgentState; docs/dds.md). SI units: m, rad, s.
# Mirrored on /coop/agent_state (measured) and /coop/true_state (the simulated plant's true state).
uint32 agent_id
uint32 cycle
float64 stamp_s          # CLOCK_MONOTONIC of the publishing host
float64[<=12] q          # joints: base x, y, yaw, then the arm's
float64[<=12] qdot       # kinematic true state: the rates applied over the previous cycle; dynamic: joint velocities
uint32 flags             # bit 0 noise added; from an actuator: 1 stale command, 2 body untracked, 3 servo error, 4 link fault, 5 e-stop
