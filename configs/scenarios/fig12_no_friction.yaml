# Paper Fig 12: 2500 small + 40 medium poured at random, uniform lift h = 4 (no wall friction).
name: fig12_no_friction
description: 2500 small + 40 medium poured, 100 x 100, uniform lift h = 4
container:
  width: 100
  height: 100
  headroom: 10
  profile: {shape: uniform, amplitude: 4}
particles:
  - {species: small, count: 2500}
  - {species: medium, count: 40}
initial: {method: pour, pour_rate: 8}
cycles: 200
