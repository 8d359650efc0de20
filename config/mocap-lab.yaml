# The motion capture of the thesis' lab (chapter 6.1.5): Qualisys QTM streaming 6DOF bodies at 100 Hz.
# The host is the QTM PC on the lab's wired network (UNVERIFIED: commissioning sets it). Body names are
# QTM's 6DOF body names (drivers/README.md, "Commissioning a robot").
qtm:
  host: 192.168.1.10
  port: 22223                 # little-endian real-time port
  versions: ["1.18", "1.17"]  # tried in this order
  frequency: 100              # Hz: a multiple of the controllers' rate (10 frames per 0.1 s cycle)
  timeout: 2.0                # s: each step of the session
  rotation: column-major      # QTM's 9 rotation floats (UNVERIFIED: commissioning checks it with a known yaw)
bodies: [object, base-1, base-2]
