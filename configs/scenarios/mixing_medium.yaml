# The mixing task's start: the fig14 container with 16 medium intruders on the floor under
# 800 small particles, so that S and the Lacey index have enough intruders to be meaningful.
name: mixing_medium
description: 800 small + 16 medium (on the floor), 55 x 60, wall-friction lift profile h = 3
container:
  width: 55
  height: 60
  headroom: 10
  profile: {shape: wall_layer, amplitude: 3, edge_ratio: 0.34, wall_layer: 4}
particles:
  - {species: small, count: 800}
  - {species: medium, count: 16}
initial: {method: layered, pour_rate: 8}
cycles: 200
