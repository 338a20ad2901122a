# The mixing task's start with large intruders: the mixing_medium container with 16 large
# intruders on the floor under 800 small particles (the material suite's test split: trained
# on medium intruders, tested on large ones).
name: mixing_large
description: 800 small + 16 large (on the floor), 55 x 60, wall-friction lift profile h = 3
container:
  width: 55
  height: 60
  headroom: 10
  profile: {shape: wall_layer, amplitude: 3, edge_ratio: 0.34, wall_layer: 4}
particles:
  - {species: small, count: 800}
  - {species: large, count: 16}
initial: {method: layered, pour_rate: 8}
cycles: 200
