# Paper Fig 14: 4 medium intruders on the floor under 800 small particles, wall friction.
name: fig14_medium
description: 800 small + 4 medium (on the floor), 55 x 60, wall-friction lift profile h = 3
container:
  width: 55        # inner columns
  height: 60       # inner rows
  headroom: 10     # empty rows above the container (bounds every lift)
  profile:         # wall friction (paper Fig 13): the lift is largest at the centre
    shape: parabolic
    amplitude: 3   # h, rows of lift at the centre
    edge_ratio: 0.34
particles:
  - {species: small, count: 800}
  - {species: medium, count: 4}
initial:
  method: layered  # intruders on the floor, small particles poured on top
  pour_rate: 8
cycles: 200
