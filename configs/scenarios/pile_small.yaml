# Paper Fig 11: a pile of 5000 small particles poured at random into a 100 x 100 container.
name: pile_small
description: 5000 small particles poured, 100 x 100, no excitation
container:
  width: 100
  height: 100
  headroom: 10
  profile: {shape: uniform, amplitude: 0}
particles:
  - {species: small, count: 5000}
initial: {method: pour, pour_rate: 10}
cycles: 0
