# @package agent.creep
# TF++'s creep controller at our 10 Hz tick (see drif.agents.drif_agent.Creep): after 55 s at a
# standstill, creep forward for 1 s unless the LiDAR sees something just ahead.
stuck_s: 55.0
creep_s: 1.0
speed: 2.0
box_ahead_m: 8.0
box_half_width_m: 1.6
