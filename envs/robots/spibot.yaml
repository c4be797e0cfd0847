# HIT_Spibot-like reference quadruped (all lengths in mm, all angles in rad).
#
# Model: a rectangular base; four legs, each a planar 2R (SCARA-like) arm whose two revolute
# joints (hip yaw, knee yaw) turn about the plate normal, plus a prismatic toe that slides
# along -z into a tube hole. Base frame: x forward, y left, z up; hip yaw 0 = base +x.
#
# Why these dimensions. The gait planner's actions are lattice offsets of one foot with the base
# held still, so the reach of one foot around its nominal place fixes the stride and the size N
# of the action set. We target a disc of radius 3 pitches of the CPR1000 sheet
# (3 x 27.43 = 82.3 mm) around each nominal foot: a stride of up to ~6 pitches across that
# disc, N of order 10^2 on the 27.43 mm square and the 24.89 mm triangular lattices (small
# enough for a 64-64 Q-network), and still several pitches of slack for the base to move
# between steps. With the nominal foot r0 = 166 mm from its hip, the disc spans hip-to-foot
# distances r0 +/- 82 mm = 84..249 mm, so two equal 140 mm links (2 x 140 = 280 mm > 249 mm)
# cover it while the knee never gets closer than 54.5 deg to the straight (singular) pose.
# The joint limits below are the tightest box that contains that disc (computed from the
# closed-form IK over the disc, rounded outward to 0.5 deg), so the reachable region is the
# disc plus the thin margins a box of joint limits adds; nothing much larger.
name: spibot

base:
  # 220 x 110 mm body; the hips sit on brackets 10 mm outside its long sides, so a link
  # leaving its hip is never inside the body (body collision concerns the other links).
  half_size: [110.0, 55.0]
  # Body thickness (z), centred on the leg plane, so legs and body share a height band.
  thickness: 40.0
  # Height of the leg plane (joint axes, link centre lines) above the plate surface.
  leg_height: 45.0

# Links are capsules of this radius around their centre lines (16 mm thick links); two legs
# collide when their centre lines come closer than 2 x link_radius.
link_radius: 8.0

toe:
  # 13 mm toe: fits the CPR1000 tube bore (19.05 mm OD tube, ~16.9 mm ID) and the AP1000 one
  # (17.48 mm OD, ~15.4 mm ID) with >1 mm radial clearance.
  radius: 6.5
  # Prismatic travel along -z from the retracted position.
  stroke: 40.0
  # Tip height above the plate when retracted: the foot swings clear of plugs and tube ends.
  retracted_clearance: 10.0
  # How deep the tip goes into a hole when the foot holds (must be within the stroke).
  insertion_depth: 20.0

# Actuator speeds, only for the duration estimate of a plan (tubeclimb.mission): not part of
# the geometry, so they do not change the robot's cache hash. Defaults if omitted: 1.0 rad/s
# per hip/knee joint (small geared servos at this size), 20 mm/s for the toe.
speeds:
  max_joint_speed_rad_s: 1.0
  toe_speed_mm_s: 20.0

# Per leg: hip position in the base frame, link lengths, joint limits [lo, hi] and the nominal
# foot (base frame). The legs are mirror images of lf: mirroring in y negates both joint
# angles; mirroring in x maps the hip angle q1 -> pi - q1 and negates the knee angle.
# The knee limits never include 0, so each leg has one elbow branch and the IK is unique;
# the knees point outward to the sides (lf, rb bend with q2 < 0; rf, lb with q2 > 0).
legs:
  lf:
    hip: [80.0, 65.0]
    link1: 140.0
    link2: 140.0
    hip_limits: [1.0996, 2.3911]      # [63, 137] deg: the upper link points left and up
    knee_limits: [-2.5395, -0.9512]   # [-145.5, -54.5] deg
    nominal_foot: [200.0, 180.0]      # 166 mm from the hip at 43.8 deg
  rf:
    hip: [80.0, -65.0]
    link1: 140.0
    link2: 140.0
    hip_limits: [-2.3911, -1.0996]    # [-137, -63] deg
    knee_limits: [0.9512, 2.5395]     # [54.5, 145.5] deg
    nominal_foot: [200.0, -180.0]
  rb:
    hip: [-80.0, -65.0]
    link1: 140.0
    link2: 140.0
    hip_limits: [-2.0420, -0.7505]    # [-117, -43] deg
    knee_limits: [-2.5395, -0.9512]   # [-145.5, -54.5] deg
    nominal_foot: [-200.0, -180.0]
  lb:
    hip: [-80.0, 65.0]
    link1: 140.0
    link2: 140.0
    hip_limits: [0.7505, 2.0420]      # [43, 117] deg
    knee_limits: [0.9512, 2.5395]     # [54.5, 145.5] deg
    nominal_foot: [-200.0, 180.0]
