# Robot 1 of the thesis' lab (chapter 6): a Nexus 10011 mecanum base and a WidowX arm on one Raspberry Pi.
# Servo IDs, zeros, signs, the wheel geometry and the device paths are what commissioning measures
# (drivers/README.md, "Commissioning a robot"); these are the public WidowX / Nexus defaults, UNVERIFIED on
# the lab's robots. Units SI: m, rad, s.
robot: 1                      # the scenario's agent id
driver_period: 0.02           # s: the drivers' loop (50 Hz) on the real-time clock
arm:
  device: /dev/serial/by-id/usb-FTDI_FT232R_USB_UART_ARBOTIX1-if00-port0
  baud: 1000000
  lead: 0.1                   # s: T_lead of the rate command (goal = reference + rate x lead)
  reply_timeout: 0.015        # s per transaction
  status_every: 10            # periods between two servo status reads (error bits, temperature, voltage)
  fault_temperature: 60       # degC
  joints:                     # alpha_1 .. alpha_3 of the model, in order: motors 2, 3, 4 (thesis 6.1.2)
    - {servo: 2, model: mx-64, sign: 1, zero_tick: 2048, min: -1.5707963268, max: 1.5707963268}
    - {servo: 3, model: mx-64, sign: 1, zero_tick: 2048, min: 0.05, max: 1.5707963268}
    - {servo: 4, model: mx-28, sign: 1, zero_tick: 2048, min: -1.5707963268, max: 1.5707963268}
  hold:                       # torque on at their position, never commanded
    - {servo: 1, model: mx-28}
    - {servo: 5, model: ax-12a}
    - {servo: 6, model: ax-12a}
base:
  device: /dev/serial/by-id/usb-Arduino_Nexus_BASE1-if00
  baud: 115200
  wheel_radius: 0.05          # m: 100 mm mecanum wheels
  half_wheelbase: 0.15        # m: l_x
  half_track: 0.15            # m: l_y
  wheel_sign: [1, 1, 1, 1]    # FL, FR, RL, RR
  ttl: 0.3                    # s: the board stops a setpoint this old
  reply_timeout: 0.02
  missed_replies_for_fault: 3
mocap:
  body: base-1                # the QTM 6DOF body of this base
  timeout: 0.25               # s: the own pose older than this stops the robot (frames come once per 0.1 s
                              # cycle: one frame late or lost is no fault, two in a row are)
limits:
  base_speed: 0.2             # m/s (thesis 6.3)
  base_yaw_rate: 0.7          # rad/s
  joint_rate: 0.7             # rad/s
  base_accel: 1.0             # m/s^2: a stop from 0.2 m/s takes 0.2 s (2 sampling periods)
  base_yaw_accel: 3.5         # rad/s^2
  joint_accel: 3.5            # rad/s^2
  watchdog_periods: 3
