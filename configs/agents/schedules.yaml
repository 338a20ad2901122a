# Fixed excitation schedules (agents/schedules.py). Lifts are commanded rows at the zone
# centres, before the container's wall-friction attenuation and the task's minimum mean lift.
uniform:        {lift: 3.0}                         # the same lift everywhere, every cycle
centre_peaked:  {centre: 4.0, wall: 1.0}            # most in the middle, like the wall profile
inverse:        {centre: 0.0, wall: 5.0}            # most at the walls: compensates wall friction
ramp_up:        {start: 1.0, end: 5.0, cycles: 200} # uniform amplitude rising linearly
ramp_down:      {start: 5.0, end: 1.0, cycles: 200} # uniform amplitude falling linearly
pulsed:         {lift: 5.0, rest: 0.0, on_cycles: 3, off_cycles: 7}  # bursts, then rest
random:         {low: 0.0, high: 5.0, seed: 0}      # each zone uniform in [low, high]
feedback:       {gain: 8.0, base: 2.0, target: 0.0} # inverse profile scaled by the observed S
