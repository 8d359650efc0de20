# A controller's plan of cycle `cycle` (coop's coop_ObjectPlan): the predicted object trajectory and bases, k = 0..steps,
# and what its solver did. The centralized controller's has agent_id 4294967295. Mirrored on /coop/object_plan.
uint32 agent_id
uint32 cycle
uint32 priority_rank
float64 sampling_time_s
uint32 steps
float64[<=1005] object_poses       # [x, y, z, roll, yaw] per step
float64[<=1005] object_velocities  # the dynamic model's; empty for the kinematic
float64[<=603] base_poses          # [x, y, yaw] per step
string<=16 status                  # solved, acceptable, iteration_limit, time_limit, infeasible, failed
string<=16 source                  # solved, fallback, stopped, recovering
string<=8 solver                   # ipopt, sqp, rti
uint32 iterations
float64 solve_time_ms
uint32 shifts
