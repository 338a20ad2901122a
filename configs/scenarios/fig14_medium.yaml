# Paper Fig 14: 4 medium intruders on the floor under 800 small particles, wall friction.
name: fig14_medium
description: 800 small + 4 medium (on the floor), 55 x 60, wall-friction lift profile h = 3
container:
  width: 55        # inner columns
  height: 60       # inner rows
  headroom: 10     # empty rows above the container (bounds every lift)
  profile:             # wall friction (paper Fig 13): it holds back the cells by the walls
    shape: wall_layer  # lift h, except in the columns next to each wall
    amplitude: 3       # h, rows of lift at the centre
    edge_ratio: 0.34   # lift of the wall columns / h (rounded half up: 1 row at h = 3)
    wall_layer: 4      # columns next to each wall
particles:
  - {species: small, count: 800}
  - {species: medium, count: 4}
initial:
  method: layered  # intruders on the floor, small particles poured on top
  pour_rate: 8
cycles: 200
